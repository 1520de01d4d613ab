//! The Fig. 15 staircase run for DURATION_S simulated seconds (default 200000) with the
//! samples dropped: the run loop alone, for timing against the C reference without output
//! (`benches/c_reference/compare.sh`). Prints the step count and the final state.
//!
//!     cargo run --release -p sepiida-sim --example fig15_long -- 200000

use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use sepiida_sim::{Scenario, Simulation, paper_scenarios};

fn main() {
    let duration: f64 = std::env::args()
        .nth(1)
        .map_or(200_000.0, |a| a.parse().expect("DURATION_S is a number"));
    let v = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).expect("the paper vehicle parses");
    let text =
        paper_scenarios::FIG15.replace("duration_s = 500.0", &format!("duration_s = {duration:?}"));
    let sc = Scenario::from_toml_str(&text, &v).expect("the long staircase is valid");
    let mut lo = f64::INFINITY;
    let s = Simulation::new(v, sc)
        .run_streaming(|_| {}, |s| lo = lo.min(s.state[2]))
        .expect("the run finishes");
    println!("steps {} pitch_min {lo} state {:?}", s.steps, s.last.state);
}
