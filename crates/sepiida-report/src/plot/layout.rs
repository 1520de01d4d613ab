//! The figure's layout: the title, the panels stacked with equal heights, and the axes
//! worked out before drawing so that the stacked plots line up.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::series::draw_panel;
use super::style::{DrawResult, Stroke, TICK_FONT, X_TICKS, Y_TICKS, text};
use super::{Figure, Line, PANEL_HEIGHT_PX, PixelRect, TITLE_HEIGHT_PX, WIDTH_PX};
use crate::axes::{TickFormat, padded_range, ticks};
use crate::{Column, TimeTable};

/// A panel's y axis, worked out before drawing so that every panel can get the same
/// label-area width and the stacked plots line up.
pub(super) struct YAxis {
    /// The range in drawing space, where values are multiplied by `sign`.
    pub(super) range: (f64, f64),
    pub(super) format: TickFormat,
    pub(super) widest_label: u32,
    /// −1 for a panel with [`Panel::invert_y`]: its values are drawn negated, so that they
    /// increase downward, and its tick labels negate them back.
    pub(super) sign: f64,
}

pub(super) struct XAxis<'a> {
    pub(super) range: (f64, f64),
    pub(super) format: TickFormat,
    /// The axis description, drawn under the bottom panel only.
    pub(super) desc: Option<&'a str>,
}

/// Draws the figure; returns each panel's plotting area in pixels of `root`.
pub(super) fn draw<DB: DrawingBackend>(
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
        // The markers' labels once, in the top panel: the lines below show where they are.
        let markers = (fig.markers.as_slice(), i == 0);
        plot_areas.push(draw_panel(
            area,
            panel,
            &panels[i],
            &table.time_s,
            axes,
            markers,
            stroke,
        )?);
    }
    Ok(plot_areas)
}
