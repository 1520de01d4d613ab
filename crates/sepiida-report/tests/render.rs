//! Rendering a two-panel figure to PNG and SVG files.

use std::path::PathBuf;

use sepiida_report::{Figure, Line, Panel, ReportError, TimeTable, render_png, render_svg};

/// A directory of its own under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.subsec_nanos());
        let dir = std::env::temp_dir().join(format!(
            "sepiida-report-{tag}-{}-{nanos}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn table() -> TimeTable {
    let time_s: Vec<f64> = (0..=200).map(|i| f64::from(i) * 0.5).collect();
    let pitch = time_s
        .iter()
        .map(|t| -25.0 * (1.0 - (-t / 8.0).exp()))
        .collect();
    let depth: Vec<f64> = time_s.iter().map(|t| 0.2 * t).collect();
    let mut t = TimeTable::new(time_s);
    t.push_column("pitch", "deg", pitch).unwrap();
    t.push_column("pitch_cmd", "deg", vec![-25.0; t.len()])
        .unwrap();
    t.push_column("depth", "m", depth).unwrap();
    t
}

fn figure() -> Figure {
    Figure {
        title: "Dive at −25° pitch command".into(),
        x_label: "time (s)".into(),
        panels: vec![
            Panel::new(
                "pitch θ (deg)",
                vec![
                    Line::solid("pitch", "θ"),
                    Line::dashed("pitch_cmd", "θ command"),
                ],
            ),
            Panel::new("depth z (m)", vec![Line::solid("depth", "z")]).y_increasing_down(),
        ],
        markers: Vec::new(),
    }
}

#[test]
fn png_has_signature_and_figure_size() {
    let dir = TempDir::new("png");
    let path = dir.0.join("dive.png");
    let fig = figure();
    render_png(&table(), &fig, &path).unwrap();

    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |r: std::ops::Range<usize>| u32::from_be_bytes(bytes[r].try_into().unwrap());
    assert_eq!((be(16..20), be(20..24)), fig.size_px());
    assert_eq!(fig.size_px().0, 1200);
}

#[test]
fn svg_carries_title_and_labels_as_text() {
    let dir = TempDir::new("svg");
    let path = dir.0.join("dive.svg");
    render_svg(&table(), &figure(), &path).unwrap();

    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg"));
    // The content of each <text> element; plotters puts it on a line of its own.
    let texts: Vec<&str> = svg
        .split("<text")
        .skip(1)
        .filter_map(|t| Some(t.split_once('>')?.1.split_once("</text>")?.0.trim()))
        .collect();
    for text in [
        "Dive at −25° pitch command",
        "pitch θ (deg)",
        "depth z (m)",
        "time (s)",
        "θ command",
    ] {
        assert!(texts.contains(&text), "no <text> for {text:?} in {texts:?}");
    }
}

#[test]
fn unknown_column_names_it_and_the_available_ones() {
    let mut fig = figure();
    fig.panels[1].lines.push(Line::solid("roll", "φ"));
    let err = render_svg(&table(), &fig, "unused.svg".as_ref()).unwrap_err();
    assert!(matches!(&err, ReportError::UnknownColumn { name, .. } if name == "roll"));
    let msg = err.to_string();
    assert!(msg.contains("`roll`"), "{msg}");
    assert!(msg.contains("pitch, pitch_cmd, depth"), "{msg}");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let dir = TempDir::new("bad");
    let fig = figure();

    let empty = TimeTable::new(Vec::new());
    let err = render_png(&empty, &fig, &dir.0.join("a.png")).unwrap_err();
    assert!(matches!(err, ReportError::EmptyTable));

    let no_panels = Figure {
        panels: Vec::new(),
        ..figure()
    };
    let err = render_svg(&table(), &no_panels, &dir.0.join("a.svg")).unwrap_err();
    assert!(matches!(err, ReportError::EmptyFigure));

    let crowded = Figure {
        panels: vec![figure().panels[1].clone(); sepiida_report::MAX_PANELS + 1],
        ..figure()
    };
    let err = render_png(&table(), &crowded, &dir.0.join("a.png")).unwrap_err();
    assert!(matches!(err, ReportError::TooManyPanels { .. }));

    let missing = dir.0.join("no-such-dir").join("a.png");
    let err = render_png(&table(), &fig, &missing).unwrap_err();
    assert!(matches!(&err, ReportError::Io { path, .. } if *path == missing));

    let err = render_png(&table(), &fig, &dir.0.join("a.jpeg")).unwrap_err();
    assert!(matches!(err, ReportError::Plot { .. }));

    // Flat, all-NaN, single-sample and non-finite data still draw.
    let mut odd = TimeTable::new(vec![1.0]);
    odd.push_column("pitch", "deg", vec![f64::NAN]).unwrap();
    odd.push_column("pitch_cmd", "deg", vec![f64::INFINITY])
        .unwrap();
    odd.push_column("depth", "m", vec![3.0]).unwrap();
    render_png(&odd, &fig, &dir.0.join("odd.png")).unwrap();
    render_svg(&odd, &fig, &dir.0.join("odd.svg")).unwrap();
}
