//! The web station's HTTP and WebSocket handlers, tier 1 (Rust only, loopback): who gets
//! in (host, origin, token), what hostile requests get back, the mission check endpoint,
//! and a session with an in-process simulated vehicle (parameters, refusals, upload,
//! abort, the live feed).

mod common;
mod guard;
mod hostile;
mod mission;
mod vehicle;
