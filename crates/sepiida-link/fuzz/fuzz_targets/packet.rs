//! Any bytes, as one datagram and as a stream split in two, through the vehicle link with
//! and without signing: must not panic, and the parser's buffer stays bounded.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;
use sepiida_fsw::{FlightSoftware, params::Registry};
use sepiida_link::frame::MAX_FRAME_LEN;
use sepiida_link::{
    Decoder, MemoryFiles, SignatureClock, SigningKey, SigningSetup, VehicleConfig, VehicleLink,
};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};

// Parsing the vehicle file once keeps each run fast; the flight software is fresh per run
// so a crash reproduces from its input alone.
static VEHICLE: OnceLock<Vehicle> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let vehicle = VEHICLE
        .get_or_init(|| Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap())
        .clone();
    let mut fsw = FlightSoftware::new(vehicle, Registry::default());
    let mut files = MemoryFiles::new();
    files.insert("/logs/a.mcap", vec![0; 512]);
    let mut out = Vec::new();
    for signing in [false, true] {
        let config = VehicleConfig {
            signing: signing.then(|| SigningSetup {
                key: SigningKey::from_bytes([3; 32]),
                link_id: 0,
                clock: SignatureClock::resume(0),
            }),
            ..VehicleConfig::default()
        };
        let mut link = VehicleLink::new(config);
        link.receive(0.0, data, &mut fsw, &mut files, &mut out);
        // Whatever streams the input started run too.
        let mut streamed = Vec::new();
        link.poll(1.0, &fsw, &mut files, &mut streamed);
    }
    let mut d = Decoder::default();
    let mut frames = Vec::new();
    let cut = data.first().map_or(0, |&b| b as usize).min(data.len());
    d.push(&data[..cut], 0.0, None, &mut frames);
    d.push(&data[cut..], 0.0, None, &mut frames);
    assert!(d.buffered() < MAX_FRAME_LEN);
});
