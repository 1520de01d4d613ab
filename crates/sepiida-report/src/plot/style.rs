//! What the parts of a figure share: the line colours, the grid, the text styles, the tick
//! counts and how lines are stroked on each backend.

use plotters::prelude::*;
use plotters::style::FontFamily;

/// Line colours, the matplotlib "tab10" cycle: distinct, and familiar from papers.
pub(super) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];
pub(super) const GRID: RGBColor = RGBColor(220, 220, 220);

pub(super) fn text(size: f64) -> TextStyle<'static> {
    TextStyle::from((FontFamily::SansSerif, size).into_font()).color(&BLACK)
}

pub(super) type DrawResult<DB, T = ()> =
    Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

pub(super) const TICK_FONT: f64 = 17.0;
pub(super) const X_TICKS: usize = 12;
pub(super) const Y_TICKS: usize = 7;

/// How the lines of a figure are stroked, which depends on the backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Stroke {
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
pub(super) const PIXEL_COPIES: [(i32, i32); 3] = [(0, 0), (1, 0), (0, 1)];

/// Colour of the markers and their labels: apart from every line colour, so that a marker
/// never reads as data.
pub(super) const MARKER: RGBColor = RGBColor(170, 0, 85);
pub(super) const MARKER_FONT: f64 = 15.0;
