//! Writes a CSV, PNG and SVG report of a made-up dive, for looking at the figure style.
//!
//! `cargo run -p sepiida-report --example dive_report -- /tmp/report-example`
//! writes `/tmp/report-example.{csv,png,svg}` (default: `report-example` in the temp dir).

use std::path::PathBuf;

use sepiida_report::{Figure, Line, Panel, TimeTable, render_png, render_svg};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let stem = std::env::args_os().nth(1).map_or_else(
        || std::env::temp_dir().join("report-example"),
        PathBuf::from,
    );

    // A second-order pitch response to a step command, and the glide it produces.
    let time_s: Vec<f64> = (0..=1200).map(|i| f64::from(i) * 0.1).collect();
    let cmd: Vec<f64> = time_s
        .iter()
        .map(|&t| if t < 60.0 { -25.0 } else { 25.0 })
        .collect();
    let (mut theta, mut rate, mut pitch) = (0.0_f64, 0.0_f64, Vec::new());
    for c in &cmd {
        rate += 0.1 * (0.09 * (c - theta) - 0.35 * rate);
        theta += 0.1 * rate;
        pitch.push(theta);
    }
    let mass_cm: Vec<f64> = pitch.iter().map(|p| -0.06 * p).collect();
    let mut depth = Vec::new();
    let mut z = 0.0;
    for p in &pitch {
        z -= 0.1 * 0.25 * p.to_radians().sin();
        depth.push(z);
    }

    let mut table = TimeTable::new(time_s);
    table.push_column("pitch", "deg", pitch)?;
    table.push_column("pitch_cmd", "deg", cmd)?;
    table.push_column("r_m", "cm", mass_cm)?;
    table.push_column("depth", "m", depth)?;

    let figure = Figure {
        title: "Sawtooth glide: pitch response to a ±25° command".into(),
        x_label: "time t (s)".into(),
        panels: vec![
            Panel::new(
                "pitch θ (deg)",
                vec![
                    Line::solid("pitch", "θ simulated"),
                    Line::dashed("pitch_cmd", "θ commanded"),
                ],
            ),
            Panel::new("movable mass r (cm)", vec![Line::solid("r_m", "r")]),
            // Depth grows downward, as oceanographers draw it.
            Panel::new("depth z (m)", vec![Line::solid("depth", "z")]).y_increasing_down(),
        ],
        markers: Vec::new(),
    };

    table.write_csv(std::fs::File::create(stem.with_extension("csv"))?)?;
    render_png(&table, &figure, &stem.with_extension("png"))?;
    render_svg(&table, &figure, &stem.with_extension("svg"))?;
    println!("wrote {}.{{csv,png,svg}}", stem.display());
    Ok(())
}
