//! Stacked time-series figures, drawn with plotters on a bitmap (PNG) or SVG backend.

use std::path::Path;
use std::sync::OnceLock;

use plotters::backend::RGBPixel;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontFamily, FontStyle};

use crate::axes::{TickFormat, finite_runs, padded_range, ticks};
use crate::{Column, ReportError, TimeTable};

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

/// A titled figure of panels stacked top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above the top panel.
    pub title: String,
    /// Label of the shared time axis, e.g. "time (s)".
    pub x_label: String,
    /// The panels, top first.
    pub panels: Vec<Panel>,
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

fn plot_error(path: &Path, message: impl ToString) -> ReportError {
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

/// Line colours, the matplotlib "tab10" cycle: distinct, and familiar from papers.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];
const GRID: RGBColor = RGBColor(220, 220, 220);

fn text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FontFamily::SansSerif, size).into_font()).color(&BLACK)
}

type DrawResult<DB, T = ()> = Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

const TICK_FONT: f64 = 17.0;
const X_TICKS: usize = 12;
const Y_TICKS: usize = 7;
const LEGEND_FONT: f64 = 16.0;
/// Width of the legend's line samples, and the margin around its contents.
const LEGEND_SAMPLE_PX: u32 = 36;
const LEGEND_MARGIN_PX: u32 = 10;
/// How far plotters 0.3.7 sets a corner legend in from the plot's edges.
const LEGEND_INSET_PX: i32 = 5;

/// How the lines of a figure are stroked, which depends on the backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stroke {
    /// The backend's own 2-px stroke: the SVG hands `stroke-width="2"` to the viewer,
    /// which joins the segments properly.
    Wide,
    /// 1-px lines, drawn again one pixel to the right and one pixel down, which reads as
    /// 2 px at any slope. plotters 0.3.7's bitmap backend fills a wider stroke as a single
    /// polygon per line, and on spiky data that polygon folds over itself: gaps in the line
    /// and stray vertical strokes through the panels below (plotters-rs/plotters#549). A
    /// 1-px line only lights pixels along its own segments, so it stays in its plot.
    PixelCopies,
}

/// The offsets, in pixels, at which [`Stroke::PixelCopies`] draws each line.
const PIXEL_COPIES: [(i32, i32); 3] = [(0, 0), (1, 0), (0, 1)];

/// A panel's y axis, worked out before drawing so that every panel can get the same
/// label-area width and the stacked plots line up.
struct YAxis {
    /// The range in drawing space, where values are multiplied by `sign`.
    range: (f64, f64),
    format: TickFormat,
    widest_label: u32,
    /// −1 for a panel with [`Panel::invert_y`]: its values are drawn negated, so that they
    /// increase downward, and its tick labels negate them back.
    sign: f64,
}

struct XAxis<'a> {
    range: (f64, f64),
    format: TickFormat,
    /// The axis description, drawn under the bottom panel only.
    desc: Option<&'a str>,
}

/// Draws the figure; returns each panel's plotting area in pixels of `root`.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    table: &TimeTable,
    fig: &Figure,
    panels: &[Vec<(&Line, &Column)>],
    stroke: Stroke,
) -> DrawResult<DB, Vec<PixelRect>> {
    root.fill(&WHITE)?;
    let (title_area, body) = root.split_vertically(TITLE_HEIGHT_PX);
    let centre = Pos::new(HPos::Center, VPos::Center);
    title_area.draw_text(
        &fig.title,
        &text(26.0).pos(centre),
        (WIDTH_PX as i32 / 2, TITLE_HEIGHT_PX as i32 / 2 + 4),
    )?;

    let x_range = padded_range(table.time_s.iter().copied(), 0.0);
    let x_format = TickFormat::for_ticks(&ticks(x_range, X_TICKS));
    let mut y_axes = Vec::with_capacity(panels.len());
    for (panel, lines) in fig.panels.iter().zip(panels) {
        let sign = if panel.invert_y { -1.0 } else { 1.0 };
        let values = lines
            .iter()
            .flat_map(|(_, c)| c.values.iter().map(move |v| sign * v));
        let range = padded_range(values, 0.05);
        let ticks = ticks(range, Y_TICKS);
        let format = TickFormat::for_ticks(&ticks);
        let mut widest_label = 0;
        for v in ticks {
            let (w, _) = root.estimate_text_size(&format.apply(sign * v), &text(TICK_FONT))?;
            widest_label = widest_label.max(w);
        }
        y_axes.push(YAxis {
            range,
            format,
            widest_label,
            sign,
        });
    }
    // Tick labels, the gap to them, and the rotated axis description.
    let y_label_area = y_axes.iter().map(|a| a.widest_label).max().unwrap_or(0) + 52;

    // Equal plot heights: the bottom panel alone is taller, by the axis description.
    let breaks: Vec<i32> = (1..panels.len())
        .map(|i| (i as u32 * PANEL_HEIGHT_PX) as i32)
        .collect();
    let areas = body.split_by_breakpoints([] as [i32; 0], breaks);
    let mut plot_areas = Vec::with_capacity(panels.len());
    for (i, ((area, panel), y_axis)) in areas.iter().zip(&fig.panels).zip(&y_axes).enumerate() {
        let x_axis = XAxis {
            range: x_range,
            format: x_format,
            desc: (i + 1 == panels.len()).then_some(fig.x_label.as_str()),
        };
        let axes = (x_axis, y_axis, y_label_area);
        plot_areas.push(draw_panel(
            area,
            panel,
            &panels[i],
            &table.time_s,
            axes,
            stroke,
        )?);
    }
    Ok(plot_areas)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    lines: &[(&Line, &Column)],
    time_s: &[f64],
    (x, y, y_label_area): (XAxis, &YAxis, u32),
    stroke: Stroke,
) -> DrawResult<DB, PixelRect> {
    let x_label_area = 36
        + if x.desc.is_some() {
            X_DESC_HEIGHT_PX
        } else {
            0
        };
    let mut chart = ChartBuilder::on(area)
        .margin_top(14)
        .margin_right(40)
        .margin_left(10)
        .x_label_area_size(x_label_area)
        .y_label_area_size(y_label_area)
        .build_cartesian_2d(x.range.0..x.range.1, y.range.0..y.range.1)?;

    let x_fmt = |v: &f64| x.format.apply(*v);
    let y_fmt = |v: &f64| y.format.apply(y.sign * *v);
    let mut mesh = chart.configure_mesh();
    mesh.bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK)
        .x_labels(X_TICKS)
        .y_labels(Y_TICKS)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(text(TICK_FONT))
        .axis_desc_style(text(19.0))
        .y_desc(panel.y_label.as_str());
    if let Some(desc) = x.desc {
        mesh.x_desc(desc);
    }
    mesh.draw()?;

    // Each line's finite stretches in drawing space, and the same in pixels of the
    // plotting area: the bitmap draws those, and the legend is placed by them.
    let plot = chart.plotting_area().strip_coord_spec();
    let base = plot.get_base_pixel();
    let runs: Vec<Vec<Vec<(f64, f64)>>> = lines
        .iter()
        .map(|(_, column)| {
            let runs = finite_runs(time_s, &column.values).into_iter();
            runs.map(|run| run.into_iter().map(|(t, v)| (t, y.sign * v)).collect())
                .collect()
        })
        .collect();
    let pixel_runs: Vec<Vec<Vec<(i32, i32)>>> = runs
        .iter()
        .map(|line| {
            let to_pixels = |run: &Vec<(f64, f64)>| {
                let pixel = |p| {
                    let (px, py) = chart.backend_coord(p);
                    (px - base.0, py - base.1)
                };
                run.iter().map(pixel).collect()
            };
            line.iter().map(to_pixels).collect()
        })
        .collect();

    for (k, ((line, _), (runs, pixel_runs))) in
        lines.iter().zip(runs.iter().zip(&pixel_runs)).enumerate()
    {
        let colour = PALETTE[k % PALETTE.len()];
        let dashed = line.style == LineStyle::Dashed;
        // The legend entry rides on an empty series, so that every line has exactly one,
        // an all-NaN column included, however many stretches the line is drawn in.
        let entry = chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label(line.label.as_str());
        // The legend's sample, stroked as the line is: two strokes make a short dash
        // pattern; joined, a solid sample.
        let (a, b) = if dashed { (9, 15) } else { (12, 12) };
        match stroke {
            Stroke::Wide => {
                let style = colour.stroke_width(2);
                entry.legend(move |at| {
                    EmptyElement::at(at)
                        + PathElement::new([(-2, 0), (a, 0)], style)
                        + PathElement::new([(b, 0), (26, 0)], style)
                })
            }
            // Horizontal, so a copy one pixel down is all the width it needs.
            Stroke::PixelCopies => entry.legend(move |at| {
                EmptyElement::at(at)
                    + PathElement::new([(-2, 0), (a, 0)], colour)
                    + PathElement::new([(-2, 1), (a, 1)], colour)
                    + PathElement::new([(b, 0), (26, 0)], colour)
                    + PathElement::new([(b, 1), (26, 1)], colour)
            }),
        };
        for (run, pixels) in runs.iter().zip(pixel_runs) {
            if let &[point] = run.as_slice() {
                // A sample with no finite neighbour makes no line; mark it so it is seen.
                chart.draw_series([Circle::new(point, 3, colour.filled())])?;
                continue;
            }
            match stroke {
                Stroke::Wide => {
                    let style = colour.stroke_width(2);
                    let points = run.iter().copied();
                    if dashed {
                        chart.draw_series(DashedLineSeries::new(points, 9, 6, style))?;
                    } else {
                        chart.draw_series(LineSeries::new(points, style))?;
                    }
                }
                Stroke::PixelCopies => {
                    // The time axis ends at the last sample, on the frame: a copy shifted
                    // past the frame is held on it.
                    let (w, h) = plot.dim_in_pixel();
                    let (max_x, max_y) = (w as i32 - 1, h as i32 - 1);
                    for (dx, dy) in PIXEL_COPIES {
                        let shifted: Vec<_> = pixels
                            .iter()
                            .map(|&(px, py)| ((px + dx).min(max_x), (py + dy).min(max_y)))
                            .collect();
                        if dashed {
                            plot.draw(&DashedPathElement::new(shifted, 9, 6, colour))?;
                        } else {
                            plot.draw(&PathElement::new(shifted, colour))?;
                        }
                    }
                }
            }
        }
    }

    // Close the frame on all four sides, over the data, like a journal figure.
    let (w, h) = plot.dim_in_pixel();
    plot.draw(&Rectangle::new(
        [(0, 0), (w as i32 - 1, h as i32 - 1)],
        BLACK.stroke_width(1),
    ))?;

    if lines.len() > 1 {
        let legend_font = text(LEGEND_FONT);
        let (mut label_w, mut last_label_h) = (0, 0);
        for (line, _) in lines {
            let (w, h) = plot.estimate_text_size(&line.label, &legend_font)?;
            label_w = label_w.max(w);
            last_label_h = h;
        }
        // The box plotters 0.3.7 draws (SeriesLabelStyle::draw): labels 1.25 font sizes
        // apart, the line samples to their left, a margin all round.
        let rows_h = ((lines.len() - 1) as f64 * 1.25 * LEGEND_FONT).round() as u32;
        let box_size = (
            label_w + LEGEND_SAMPLE_PX + 2 * LEGEND_MARGIN_PX,
            rows_h + last_label_h + 2 * LEGEND_MARGIN_PX,
        );
        let position = legend_position(&pixel_runs, (w, h), box_size);
        chart
            .configure_series_labels()
            .position(position)
            .margin(LEGEND_MARGIN_PX)
            .legend_area_size(LEGEND_SAMPLE_PX)
            .label_font(legend_font)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(170, 170, 170))
            .draw()?;
    }
    let (xs, ys) = plot.get_pixel_range();
    Ok(PixelRect {
        x: (xs.start, xs.end),
        y: (ys.start, ys.end),
    })
}

/// Where the legend covers the least of the lines, so that it hides as little data as it
/// can (matplotlib's "best"): of the corners and the middles of the sides, the one whose
/// box covers least; ties go to the corners, the upper right first.
///
/// Coverage is counted in pixels of the plotting area (`plot_size`), at every pixel step
/// along each line: a spike between two far-apart samples counts as what it looks like,
/// not as the two samples alone. `runs` holds, per line, its stretches in those pixels.
fn legend_position(
    runs: &[Vec<Vec<(i32, i32)>>],
    plot_size: (u32, u32),
    box_size: (u32, u32),
) -> SeriesLabelPosition {
    use SeriesLabelPosition::*;
    let (w, h) = (plot_size.0 as i32, plot_size.1 as i32);
    let (bw, bh) = (box_size.0 as i32, box_size.1 as i32);
    // A line just outside the border still touches it once stroked: widen by the stroke.
    let pad = 2;
    let span = |start: i32, len: i32| (start - pad, start + len + pad);
    // Where plotters 0.3.7 puts the box's left or top edge (layout_label_area).
    let (left, centre, right) = (
        span(LEGEND_INSET_PX, bw),
        span((w - bw) / 2, bw),
        span(w - LEGEND_INSET_PX - bw, bw),
    );
    let (top, middle, bottom) = (
        span(LEGEND_INSET_PX, bh),
        span((h - bh) / 2, bh),
        span(h - LEGEND_INSET_PX - bh, bh),
    );
    // min_by_key keeps the first of equal minima, hence this order.
    let candidates = [
        (UpperRight, right, top),
        (UpperLeft, left, top),
        (LowerRight, right, bottom),
        (LowerLeft, left, bottom),
        (MiddleRight, right, middle),
        (MiddleLeft, left, middle),
        (UpperMiddle, centre, top),
        (LowerMiddle, centre, bottom),
    ]
    .map(|(position, x, y)| (position, PixelRect { x, y }));
    let mut counts = [0usize; 8];
    for run in runs.iter().flatten() {
        along(run, |p| {
            for (count, (_, rect)) in counts.iter_mut().zip(&candidates) {
                *count += usize::from(rect.contains(p));
            }
        });
    }
    candidates
        .into_iter()
        .zip(counts)
        .min_by_key(|&(_, count)| count)
        .map_or(UpperRight, |((position, _), _)| position)
}

/// Calls `visit` at every pixel step along the polyline `run` (one per pixel of its longer
/// extent, per segment), and at a lone point.
fn along(run: &[(i32, i32)], mut visit: impl FnMut((i32, i32))) {
    for seg in run.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        let (dx, dy) = (
            i64::from(b.0) - i64::from(a.0),
            i64::from(b.1) - i64::from(a.1),
        );
        let steps = dx.abs().max(dy.abs()).max(1);
        for i in 0..steps {
            // The offsets are at most the segment's own extent, which fits an i32.
            let step = |d: i64| (d * i / steps) as i32;
            visit((a.0 + step(dx), a.1 + step(dy)));
        }
    }
    if let Some(&last) = run.last() {
        visit(last);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether a pixel is drawn in a line colour: everything else in a figure (background,
    /// grid, frame, text, legend border) is grey, and so is every blend of greys.
    fn is_line_colour(p: &[u8]) -> bool {
        p[0] != p[1] || p[1] != p[2]
    }

    /// Pixels of the line colours, as (x, y).
    fn line_pixels(bitmap: &Bitmap) -> Vec<(i32, i32)> {
        let width = bitmap.size.0 as usize;
        bitmap
            .rgb
            .chunks_exact(3)
            .enumerate()
            .filter(|(_, p)| is_line_colour(p))
            .map(|(i, _)| ((i % width) as i32, (i / width) as i32))
            .collect()
    }

    /// Zeros with isolated spikes, like the speed of the at-rest Fig. 15 run: every 20 s a
    /// jump, held for three samples and decaying over a dozen, then a faint ripple; the
    /// jumps a little off the grid and of slightly different heights, so that they fall
    /// on different pixel phases. Drawn 2 px wide by plotters' bitmap backend, this spilled
    /// strokes into the panel below (plotters#549).
    fn spiky(n: usize) -> Vec<f64> {
        let mut v = vec![0.0; n];
        for k in 1..n / 200 {
            let start = k * 200 + (k * 7) % 5;
            let peak = 0.0018 * (1.0 + 0.02 * (k % 3) as f64);
            for (j, v) in v.iter_mut().skip(start).take(200).enumerate() {
                let jump = if j < 3 {
                    peak
                } else {
                    peak * 0.6_f64.powi(j as i32 - 2)
                };
                let ripple = 6e-5 * (1.0 - (j as f64 * std::f64::consts::PI / 100.0).cos());
                *v = if j < 15 { jump } else { ripple };
            }
        }
        v
    }

    fn spiky_table() -> TimeTable {
        let n = 5001;
        let time_s: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
        let mut table = TimeTable::new(time_s);
        table.push_column("up", "m/s", spiky(n)).unwrap();
        table
            .push_column("nothing", "m", vec![f64::NAN; n])
            .unwrap();
        table
    }

    #[test]
    fn png_lines_stay_in_their_own_panel_plotters_549() {
        // Only the middle panel draws anything, so every pixel of a line colour belongs
        // to it; the panels above and below have nothing of their own to hide a leak.
        let fig = Figure {
            title: "spikes".into(),
            x_label: "time (s)".into(),
            panels: vec![
                Panel::new("above", vec![Line::solid("nothing", "nothing")]),
                Panel::new("speed (m/s)", vec![Line::solid("up", "speed")]),
                Panel::new("below", vec![Line::solid("nothing", "nothing")]),
            ],
        };
        let bitmap = render_rgb(&spiky_table(), &fig, "spikes.png".as_ref()).unwrap();
        let plot = bitmap.plot_areas[1];
        let pixels = line_pixels(&bitmap);
        let outside: Vec<_> = pixels.iter().filter(|&&p| !plot.contains(p)).collect();
        assert!(
            outside.is_empty(),
            "{} line pixels outside the panel {plot:?}, e.g. {:?}",
            outside.len(),
            &outside[..outside.len().min(5)]
        );

        // And the spikes are whole: every row from near the top of the plot down to the
        // baseline has line pixels at the first upward spike (t = 20 s of 500 s).
        let (x0, x1) = plot.x;
        let (y0, y1) = plot.y;
        let spike_x = x0 + (f64::from(x1 - x0) * 20.0 / 500.0).round() as i32;
        let h = y1 - y0;
        for y in (y0 + h / 10)..(y0 + 4 * h / 10) {
            assert!(
                pixels
                    .iter()
                    .any(|&(px, py)| py == y && (px - spike_x).abs() <= 3),
                "gap in the spike at row {y}"
            );
        }
    }

    #[test]
    fn invert_y_draws_larger_values_lower() {
        let mut table = TimeTable::new(vec![0.0, 1.0]);
        table.push_column("depth", "m", vec![0.0, 10.0]).unwrap();
        let panel = Panel::new("depth (m)", vec![Line::solid("depth", "depth")]);
        let fig = |panel: Panel| Figure {
            title: String::new(),
            x_label: "t".into(),
            panels: vec![panel],
        };
        // Mean height of the line in the left and the right tenth of the plot.
        let ends = |panel: Panel| {
            let bitmap = render_rgb(&table, &fig(panel), "depth.png".as_ref()).unwrap();
            let (x0, x1) = bitmap.plot_areas[0].x;
            let tenth = (x1 - x0) / 10;
            let pixels = line_pixels(&bitmap);
            let mean_y = |range: std::ops::Range<i32>| {
                let ys: Vec<f64> = pixels
                    .iter()
                    .filter(|(x, _)| range.contains(x))
                    .map(|&(_, y)| f64::from(y))
                    .collect();
                assert!(!ys.is_empty());
                ys.iter().sum::<f64>() / ys.len() as f64
            };
            (mean_y(x0..x0 + tenth), mean_y(x1 - tenth..x1))
        };
        let (left, right) = ends(panel.clone());
        assert!(left > right, "rising line drawn falling: {left} → {right}");
        assert!(!panel.invert_y);
        let (left, right) = ends(panel.y_increasing_down());
        assert!(left < right, "inverted line drawn rising: {left} → {right}");
    }

    #[test]
    fn invert_y_in_svg_too() {
        let mut table = TimeTable::new(vec![0.0, 1.0]);
        table.push_column("depth", "m", vec![0.0, 10.0]).unwrap();
        let dir =
            std::env::temp_dir().join(format!("sepiida-report-invert-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("depth.svg");
        // The first and last y of the line: the polyline in the first palette colour.
        let ends = |panel: Panel| {
            let fig = Figure {
                title: String::new(),
                x_label: "t".into(),
                panels: vec![panel],
            };
            render_svg(&table, &fig, &path).unwrap();
            let svg = std::fs::read_to_string(&path).unwrap();
            let points = svg
                .split("<polyline")
                .find(|p| p.contains("stroke=\"#1F77B4\""))
                .and_then(|p| p.split("points=\"").nth(1))
                .and_then(|p| p.split('"').next())
                .unwrap()
                .to_owned();
            let ys: Vec<i32> = points
                .split_whitespace()
                .map(|xy| xy.split(',').nth(1).unwrap().parse().unwrap())
                .collect();
            (ys[0], ys[ys.len() - 1])
        };
        let panel = Panel::new("depth (m)", vec![Line::solid("depth", "depth")]);
        let (first, last) = ends(panel.clone());
        let (first_down, last_down) = ends(panel.y_increasing_down());
        let _ = std::fs::remove_dir_all(&dir);
        // SVG y grows downward.
        assert!(first > last, "{first} → {last}");
        assert!(first_down < last_down, "{first_down} → {last_down}");
    }

    #[test]
    fn legend_avoids_a_line_between_distant_samples() {
        let (w, h) = (1000, 300);
        let box_size = (200, 60);
        // A floor along the bottom, and a steep rise whose two samples lie outside the
        // upper-right box while the segment between them crosses it.
        let floor = vec![(0, 290), (999, 290)];
        let rise = vec![(700, 150), (999, 0)];
        let runs = vec![vec![floor], vec![rise]];
        let position = legend_position(&runs, (w, h), box_size);
        assert!(
            matches!(position, SeriesLabelPosition::UpperLeft),
            "{position:?}"
        );
    }

    #[test]
    fn legend_takes_the_least_covered_place_when_none_is_clear() {
        let (w, h) = (1000, 300);
        // Lines along the top and the bottom, and through the middle, short of the right
        // edge: the middle right is covered least.
        let runs = vec![
            vec![vec![(0, 20), (999, 20)]],
            vec![vec![(0, 280), (999, 280)]],
            vec![vec![(0, 150), (850, 150)]],
        ];
        let position = legend_position(&runs, (w, h), (200, 60));
        assert!(
            matches!(position, SeriesLabelPosition::MiddleRight),
            "{position:?}"
        );
        // No lines: the upper right.
        let position = legend_position(&[], (w, h), (200, 60));
        assert!(
            matches!(position, SeriesLabelPosition::UpperRight),
            "{position:?}"
        );
    }
}
