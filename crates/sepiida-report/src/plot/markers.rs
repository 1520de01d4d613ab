//! Markers: a vertical dashed line through a panel at each marked moment, and in the top
//! panel its label beside the line's top.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::{DrawResult, MARKER, MARKER_FONT, Stroke};

/// Labels of markers close together would overlap: each is set this far below the one
/// before, over this many rows, then back at the top.
const LABEL_ROW_PX: i32 = 18;
const LABEL_ROWS: usize = 3;
/// Gap between the line and its label.
const LABEL_GAP_PX: i32 = 4;

/// Draws the markers at `at`, (x in pixels of `plot`, label), with their labels when
/// `labelled`; one whose label would run past the right edge has it on the line's left.
pub(super) fn draw_markers<DB: DrawingBackend>(
    plot: &DrawingArea<DB, Shift>,
    at: &[(i32, &str)],
    labelled: bool,
    stroke: Stroke,
) -> DrawResult<DB> {
    let (w, h) = plot.dim_in_pixel();
    let bottom = h as i32 - 1;
    for (k, &(x, label)) in at.iter().enumerate() {
        match stroke {
            Stroke::Wide => plot.draw(&DashedPathElement::new(
                [(x, 0), (x, bottom)],
                8,
                5,
                MARKER.stroke_width(2),
            ))?,
            // A second 1-px line one pixel to the right: 2 px wide, as the lines are.
            Stroke::PixelCopies => {
                for dx in [0, 1] {
                    let x = (x + dx).min(w as i32 - 1);
                    plot.draw(&DashedPathElement::new([(x, 0), (x, bottom)], 8, 5, MARKER))?;
                }
            }
        }
        if !labelled || label.is_empty() {
            continue;
        }
        let style =
            TextStyle::from((FontFamily::SansSerif, MARKER_FONT).into_font()).color(&MARKER);
        let (text_w, _) = plot.estimate_text_size(label, &style)?;
        let y = LABEL_GAP_PX + (k % LABEL_ROWS) as i32 * LABEL_ROW_PX;
        let fits_right = x + LABEL_GAP_PX + text_w as i32 <= w as i32;
        let (anchor, text_x) = if fits_right {
            (HPos::Left, x + LABEL_GAP_PX + 1)
        } else {
            (HPos::Right, x - LABEL_GAP_PX)
        };
        plot.draw_text(label, &style.pos(Pos::new(anchor, VPos::Top)), (text_x, y))?;
    }
    Ok(())
}
