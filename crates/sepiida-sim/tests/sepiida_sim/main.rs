//! `sepiida-sim`'s integration tests, one test binary: the paper's open-loop experiments,
//! physics checks, scenario files, the run loop, the flight software flown in lockstep SITL, every
//! injectable fault on every mission, and a restart at depth.

mod batch;
mod fault_table;
mod paper_scenarios;
mod physics;
mod restart_at_depth;
mod run_loop;
mod scenario_file;
mod sitl;
