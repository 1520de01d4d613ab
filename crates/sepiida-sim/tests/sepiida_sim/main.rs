//! `sepiida-sim`'s integration tests, one test binary: the paper's open-loop experiments,
//! physics checks, scenario files, the run loop and the flight software flown in lockstep SITL.

mod paper_scenarios;
mod physics;
mod run_loop;
mod scenario_file;
mod sitl;
