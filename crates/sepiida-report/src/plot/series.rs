//! One panel: its grid and axes, its lines (stroked for the backend), the markers, the
//! frame and the legend.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::layout::{XAxis, YAxis};
use super::legend::{LEGEND_FONT, LEGEND_MARGIN_PX, LEGEND_SAMPLE_PX, legend_position};
use super::markers::draw_markers;
use super::style::{
    DrawResult, GRID, PALETTE, PIXEL_COPIES, Stroke, TICK_FONT, X_TICKS, Y_TICKS, text,
};
use super::{Line, LineStyle, Marker, Panel, PixelRect, X_DESC_HEIGHT_PX};
use crate::Column;
use crate::axes::finite_runs;

/// Draws one panel; returns its plotting area in pixels of the figure.
pub(super) fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    lines: &[(&Line, &Column)],
    time_s: &[f64],
    (x, y, y_label_area): (XAxis, &YAxis, u32),
    (markers, labelled): (&[Marker], bool),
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

    let in_range = |m: &&Marker| m.t_s >= x.range.0 && m.t_s <= x.range.1;
    let marker_px: Vec<(i32, &str)> = markers
        .iter()
        .filter(in_range)
        .map(|m| {
            (
                chart.backend_coord(&(m.t_s, y.range.0)).0 - base.0,
                m.label.as_str(),
            )
        })
        .collect();
    draw_markers(&plot, &marker_px, labelled, stroke)?;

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
