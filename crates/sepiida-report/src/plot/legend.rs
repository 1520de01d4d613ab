//! Where a panel's legend goes: the place its box covers least of the lines.

use plotters::prelude::*;

use super::PixelRect;

pub(super) const LEGEND_FONT: f64 = 16.0;
/// Width of the legend's line samples, and the margin around its contents.
pub(super) const LEGEND_SAMPLE_PX: u32 = 36;
pub(super) const LEGEND_MARGIN_PX: u32 = 10;
/// How far plotters 0.3.7 sets a corner legend in from the plot's edges.
pub(super) const LEGEND_INSET_PX: i32 = 5;

/// Where the legend covers the least of the lines, so that it hides as little data as it
/// can (matplotlib's "best"): of the corners and the middles of the sides, the one whose
/// box covers least; ties go to the corners, the upper right first.
///
/// Coverage is counted in pixels of the plotting area (`plot_size`), at every pixel step
/// along each line: a spike between two far-apart samples counts as what it looks like,
/// not as the two samples alone. `runs` holds, per line, its stretches in those pixels.
pub(super) fn legend_position(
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
