//! The renderers' tests: what the pixels and the SVG show.

use super::legend::legend_position;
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
        markers: Vec::new(),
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
        markers: Vec::new(),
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
    let dir = std::env::temp_dir().join(format!("sepiida-report-invert-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("depth.svg");
    // The first and last y of the line: the polyline in the first palette colour.
    let ends = |panel: Panel| {
        let fig = Figure {
            title: String::new(),
            x_label: "t".into(),
            panels: vec![panel],
            markers: Vec::new(),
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

#[test]
fn a_marker_is_a_line_through_every_panel_at_its_time() {
    use super::style::MARKER;
    let mut table = TimeTable::new((0..=100).map(|i| f64::from(i) * 0.1).collect());
    table
        .push_column("nothing", "m", vec![f64::NAN; 101])
        .unwrap();
    let panel = || Panel::new("y (m)", vec![Line::solid("nothing", "nothing")]);
    let fig = |markers: Vec<Marker>| Figure {
        title: String::new(),
        x_label: "t".into(),
        panels: vec![panel(), panel()],
        markers,
    };
    let is_marker = |p: &[u8]| p == [MARKER.0, MARKER.1, MARKER.2];
    // Per panel, the rows with marker pixels, and the columns they are in.
    let marked = |markers: Vec<Marker>| {
        let bitmap = render_rgb(&table, &fig(markers), "m.png".as_ref()).unwrap();
        let width = bitmap.size.0 as usize;
        let pixels: Vec<(i32, i32)> = bitmap
            .rgb
            .chunks_exact(3)
            .enumerate()
            .filter(|(_, p)| is_marker(p))
            .map(|(i, _)| ((i % width) as i32, (i / width) as i32))
            .collect();
        let areas = bitmap.plot_areas.clone();
        (pixels, areas)
    };
    let (none, _) = marked(Vec::new());
    assert!(none.is_empty(), "marker colour without a marker");

    let (pixels, areas) = marked(vec![Marker::new(2.5, "ABORT LEAK")]);
    for area in &areas {
        let (x0, x1) = area.x;
        let expected_x = x0 + (f64::from(x1 - x0) * 0.25).round() as i32;
        let in_line: Vec<_> = pixels
            .iter()
            .filter(|&&(x, y)| area.contains((x, y)) && (x - expected_x).abs() <= 2)
            .collect();
        let height = area.y.1 - area.y.0;
        // Dashed 8 on, 5 off: well over half of the rows are drawn.
        let rows: std::collections::BTreeSet<i32> = in_line.iter().map(|p| p.1).collect();
        assert!(
            rows.len() as i32 > height / 2,
            "{} of {height} rows marked at x {expected_x} in {area:?}",
            rows.len()
        );
    }
    // The label, in the top panel only: marker pixels away from the line.
    let label_pixels = |area: &PixelRect| {
        let line_x = area.x.0 + (f64::from(area.x.1 - area.x.0) * 0.25).round() as i32;
        pixels
            .iter()
            .filter(|&&p| area.contains(p) && p.0 > line_x + 3)
            .count()
    };
    assert!(label_pixels(&areas[0]) > 20, "no label in the top panel");
    assert_eq!(label_pixels(&areas[1]), 0, "a label in the lower panel");
}
