//! Stacked time-series figures, drawn with plotters on a bitmap (PNG) or SVG backend.
//!
//! This file holds what a caller describes (figures, panels, lines, markers) and the two
//! renderers; the drawing is split by job: [`layout`] stacks the panels and works out their
//! axes, [`series`] draws one panel's lines, [`legend`] places the legend, [`markers`]
//! draws the marked moments, [`style`] holds the colours, fonts and strokes they share.

mod layout;
mod legend;
mod markers;
mod series;
mod style;
#[cfg(test)]
mod tests;

use std::path::Path;
use std::sync::OnceLock;

use plotters::backend::RGBPixel;
use plotters::prelude::*;
use plotters::style::{FontFamily, FontStyle};

use crate::{Column, ReportError, TimeTable};
use layout::draw;
use style::Stroke;

/// Figure width in pixels.
pub const WIDTH_PX: u32 = 1200;
/// Height of one panel in pixels; the figure adds room for the title and the time axis.
pub const PANEL_HEIGHT_PX: u32 = 350;
/// Most panels in one figure: beyond this the image grows past 10 000 px in height, and a
/// reader is better served by several figures.
pub const MAX_PANELS: usize = 32;
const TITLE_HEIGHT_PX: u32 = 50;
/// Extra height of the bottom panel, for the time-axis description.
const X_DESC_HEIGHT_PX: u32 = 30;

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// A continuous line, for measured or simulated quantities.
    #[default]
    Solid,
    /// A dashed line, typically for a command or reference.
    Dashed,
}

/// One line in a panel: which column to draw and how.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Name of a column of the table.
    pub column: String,
    /// Legend text.
    pub label: String,
    /// Stroke style.
    pub style: LineStyle,
}

impl Line {
    /// A solid line for `column`, labelled `label`.
    pub fn solid(column: impl Into<String>, label: impl Into<String>) -> Self {
        Self {
            column: column.into(),
            label: label.into(),
            style: LineStyle::Solid,
        }
    }

    /// A dashed line for `column`, labelled `label`.
    pub fn dashed(column: impl Into<String>, label: impl Into<String>) -> Self {
        Self {
            style: LineStyle::Dashed,
            ..Self::solid(column, label)
        }
    }
}

/// One panel of a figure: its own y axis, sharing the time axis with the others.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Y-axis label with its unit, e.g. "pitch θ (deg)".
    pub y_label: String,
    /// The lines drawn in this panel; a legend appears when there is more than one.
    pub lines: Vec<Line>,
    /// Values increase downward: depth drawn as oceanographers draw it, the surface at the
    /// top. False (the default) puts larger values higher, as usual.
    pub invert_y: bool,
}

impl Panel {
    /// A panel labelled `y_label` drawing `lines`, larger values higher.
    pub fn new(y_label: impl Into<String>, lines: Vec<Line>) -> Self {
        Self {
            y_label: y_label.into(),
            lines,
            invert_y: false,
        }
    }

    /// The same panel with values increasing downward (sets [`Panel::invert_y`]).
    pub fn y_increasing_down(self) -> Self {
        Self {
            invert_y: true,
            ..self
        }
    }
}

/// A moment marked across every panel (an abort, a mode change): a vertical dashed line at
/// its time, labelled at the top of the top panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Its time, on the figure's time axis (s). One outside the axis is not drawn.
    pub t_s: f64,
    /// What happened, e.g. "ABORT LEAK".
    pub label: String,
}

impl Marker {
    /// A marker at `t_s` labelled `label`.
    pub fn new(t_s: f64, label: impl Into<String>) -> Self {
        Self {
            t_s,
            label: label.into(),
        }
    }
}

/// A titled figure of panels stacked top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above the top panel.
    pub title: String,
    /// Label of the shared time axis, e.g. "time (s)".
    pub x_label: String,
    /// The panels, top first.
    pub panels: Vec<Panel>,
    /// Moments marked across all panels; none for most figures.
    pub markers: Vec<Marker>,
}

impl Figure {
    /// Size of the rendered figure in pixels, (width, height): [`WIDTH_PX`] wide, and
    /// [`PANEL_HEIGHT_PX`] per panel plus room for the title and the time axis.
    pub fn size_px(&self) -> (u32, u32) {
        let panels = self.panels.len().min(MAX_PANELS) as u32;
        (
            WIDTH_PX,
            TITLE_HEIGHT_PX + panels * PANEL_HEIGHT_PX + X_DESC_HEIGHT_PX,
        )
    }
}

/// Renders `fig` from `table` as a PNG file at `path`, which must end in `.png`.
///
/// The panels share a time axis from the earliest to the latest finite time (first to
/// last for a run); each gets its own y range from its finite values plus 5 % either
/// side, increasing upward unless the panel has [`Panel::invert_y`]. NaN samples break a
/// line. Lines are 2 px wide and stay inside their panel's plot, however spiky the data.
/// The size is [`Figure::size_px`].
pub fn render_png(table: &TimeTable, fig: &Figure, path: &Path) -> Result<(), ReportError> {
    // The image encoder is chosen from the extension; say so plainly rather than pass on
    // its "unsupported format".
    let is_png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(plot_error(path, "a PNG path must end in .png"));
    }
    let bitmap = render_rgb(table, fig, path)?;
    // Creating the file first turns a missing directory or a read-only location into an
    // io::Error naming the path; the backend would only report it as a string at the end.
    std::fs::File::create(path).map_err(|source| ReportError::Io {
        path: path.to_owned(),
        source,
    })?;
    // The file backend only encodes: the picture is the one drawn in memory, so what the
    // tests inspect is what is written.
    let mut file = BitMapBackend::new(path, bitmap.size);
    let result = file
        .blit_bitmap((0, 0), bitmap.size, &bitmap.rgb)
        .and_then(|()| file.present());
    result.map_err(|e| {
        let _ = std::fs::remove_file(path);
        plot_error(path, e)
    })
}

/// A figure drawn into memory: RGB bytes, row by row from the top left.
pub(crate) struct Bitmap {
    pub(crate) rgb: Vec<u8>,
    /// (width, height) in pixels.
    pub(crate) size: (u32, u32),
    /// Each panel's plotting area (inside the axes), in pixels of the whole figure.
    // Only the tests read it: they check that every line stays inside its own.
    #[cfg_attr(not(test), allow(dead_code))]
    pub(crate) plot_areas: Vec<PixelRect>,
}

/// A pixel rectangle, half-open: x in `x.0..x.1`, y in `y.0..y.1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct PixelRect {
    pub(crate) x: (i32, i32),
    pub(crate) y: (i32, i32),
}

impl PixelRect {
    fn contains(&self, (x, y): (i32, i32)) -> bool {
        (self.x.0..self.x.1).contains(&x) && (self.y.0..self.y.1).contains(&y)
    }
}

/// Draws `fig` as [`render_png`] does, into memory; `path` only names the figure in errors.
pub(crate) fn render_rgb(
    table: &TimeTable,
    fig: &Figure,
    path: &Path,
) -> Result<Bitmap, ReportError> {
    let panels = resolve(table, fig)?;
    register_font(path)?;
    let size = fig.size_px();
    let mut rgb = vec![0; 3 * size.0 as usize * size.1 as usize];
    let plot_areas = {
        let backend = BitMapBackend::<RGBPixel>::with_buffer_and_format(&mut rgb, size)
            .map_err(|e| plot_error(path, e))?;
        let root = backend.into_drawing_area();
        draw(&root, table, fig, &panels, Stroke::PixelCopies)
            .and_then(|areas| root.present().map(|()| areas))
            .map_err(|e| plot_error(path, e))?
    };
    Ok(Bitmap {
        rgb,
        size,
        plot_areas,
    })
}

/// Renders `fig` from `table` as an SVG file at `path`, laid out as [`render_png`] does;
/// text stays text, in the viewer's "sans-serif" font.
pub fn render_svg(table: &TimeTable, fig: &Figure, path: &Path) -> Result<(), ReportError> {
    let panels = resolve(table, fig)?;
    // The SVG carries text as text, but the layout still measures it with the font.
    register_font(path)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, fig.size_px()).into_drawing_area();
        draw(&root, table, fig, &panels, Stroke::Wide)
            .and_then(|_| root.present())
            .map_err(|e| plot_error(path, e))?;
    }
    std::fs::write(path, svg).map_err(|source| ReportError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Registers the bundled DejaVu Sans as plotters' "sans-serif" family, once per process.
///
/// The generic family name is deliberate: the SVG then asks the viewer for "sans-serif",
/// which every viewer has, while the PNG gets DejaVu without fontconfig.
/// Other crates that draw with plotters (sweep histograms) call it before drawing text.
pub fn register_font(path: &Path) -> Result<(), ReportError> {
    static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FontFamily::SansSerif.as_str(), FontStyle::Normal, FONT)
            .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(plot_error(
            path,
            "the bundled DejaVu Sans font did not load",
        ))
    }
}

pub(crate) fn plot_error(path: &Path, message: impl ToString) -> ReportError {
    ReportError::Plot {
        path: path.to_owned(),
        message: message.to_string(),
    }
}

/// Per panel, the lines paired with their columns; checks everything drawing relies on.
fn resolve<'f, 't>(
    table: &'t TimeTable,
    fig: &'f Figure,
) -> Result<Vec<Vec<(&'f Line, &'t Column)>>, ReportError> {
    if table.is_empty() {
        return Err(ReportError::EmptyTable);
    }
    if fig.panels.is_empty() {
        return Err(ReportError::EmptyFigure);
    }
    if fig.panels.len() > MAX_PANELS {
        return Err(ReportError::TooManyPanels {
            count: fig.panels.len(),
            max: MAX_PANELS,
        });
    }
    table.check_lengths()?;
    let find = |line: &'f Line| {
        table
            .column(&line.column)
            .map(|c| (line, c))
            .ok_or_else(|| ReportError::UnknownColumn {
                name: line.column.clone(),
                available: table.columns.iter().map(|c| c.name.clone()).collect(),
            })
    };
    fig.panels
        .iter()
        .map(|p| p.lines.iter().map(find).collect())
        .collect()
}
