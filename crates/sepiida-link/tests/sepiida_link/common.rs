//! A vehicle link and a ground link joined by an in-memory channel that can lose frames.
#![allow(dead_code)]

use sepiida_fsw::control::{ControlTerms, ControllerKind, PitchReference};
use sepiida_fsw::estimate::{DepthEstimate, PitchEstimate, Validity};
use sepiida_fsw::params::Registry;
use sepiida_fsw::{CycleRecord, Event, FlightSoftware};
use sepiida_link::mavlink::dialects::common::MavMessage;
use sepiida_link::{
    Exchange, GcsError, GliderMode, GroundConfig, GroundLink, Inbox, MemoryFiles, SignatureClock,
    SigningKey, SigningSetup, VehicleConfig, VehicleLink,
};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};

/// A valid mission for the paper vehicle.
pub const HOLD_MISSION: &str = r#"
[mission]
name = "hold"
time_limit_s = 120
[[step]]
kind = "hold_pitch"
pitch_deg = 10
duration_s = 60
controller = "pid"
"#;

pub fn fsw() -> FlightSoftware {
    let vehicle = Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap();
    FlightSoftware::new(vehicle, Registry::default())
}

pub fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

pub fn key() -> SigningKey {
    SigningKey::from_bytes(*b"sepiida-test-key-0123456789abcde")
}

/// Which way a frame travels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    ToVehicle,
    ToGround,
}

pub type DropRule = Box<dyn FnMut(Dir, &[u8]) -> bool>;

pub struct Bench {
    pub fsw: FlightSoftware,
    pub link: VehicleLink,
    pub files: MemoryFiles,
    pub ground: GroundLink,
    pub t: f64,
    pub inbox: Inbox,
    /// Return true to lose the frame.
    pub drop: DropRule,
    /// Everything the ground received, for assertions.
    pub seen: Vec<MavMessage>,
}

impl Bench {
    pub fn new() -> Self {
        Self::with(VehicleConfig::default(), GroundConfig::default())
    }

    pub fn signed() -> Self {
        let v = VehicleConfig {
            signing: Some(SigningSetup {
                key: key(),
                link_id: 0,
                clock: SignatureClock::resume(0),
            }),
            ..VehicleConfig::default()
        };
        let g = GroundConfig {
            signing: Some(SigningSetup {
                key: key(),
                link_id: 7,
                // The ground has a real clock, well ahead of the vehicle's resumed one (and
                // the same as the `mavlink` crate's signing uses).
                clock: SignatureClock::from_unix_s(unix_now()),
            }),
            ..GroundConfig::default()
        };
        Self::with(v, g)
    }

    /// A signed bench after the ground's time sync (SYSTEM_TIME) and first signed
    /// heartbeat: the vehicle (no RTC, its clock far behind) has learnt the ground's time,
    /// so each accepts the other's signatures.
    pub fn signed_synced() -> Self {
        let mut b = Self::signed();
        let sync = b.ground.time_sync_due(b.t).unwrap();
        b.send(&sync);
        let hb = b.ground.heartbeat_due(b.t).unwrap();
        b.send(&hb);
        b
    }

    pub fn with(v: VehicleConfig, g: GroundConfig) -> Self {
        Self {
            fsw: fsw(),
            link: VehicleLink::new(v),
            files: MemoryFiles::new(),
            ground: GroundLink::new(g),
            t: 0.0,
            inbox: Inbox::default(),
            drop: Box::new(|_, _| false),
            seen: Vec::new(),
        }
    }

    /// Bytes to the vehicle, its replies back to the ground (through the drop rule), and
    /// what its streams have due.
    pub fn deliver(&mut self, datagram: &[u8]) {
        if (self.drop)(Dir::ToVehicle, datagram) {
            self.pump();
            return;
        }
        let mut replies = Vec::new();
        self.link.receive(
            self.t,
            datagram,
            &mut self.fsw,
            &mut self.files,
            &mut replies,
        );
        for r in replies {
            self.pass_to_ground(&r);
        }
        self.pump();
    }

    /// What the vehicle's streams have due now, to the ground.
    pub fn pump(&mut self) {
        let mut streamed = Vec::new();
        self.link
            .poll(self.t, &self.fsw, &mut self.files, &mut streamed);
        for ((), r) in streamed {
            self.pass_to_ground(&r);
        }
    }

    fn pass_to_ground(&mut self, r: &[u8]) {
        if (self.drop)(Dir::ToGround, r) {
            return;
        }
        let before = self.inbox.frames.len();
        self.ground.receive(self.t, r, &mut self.inbox);
        self.seen.extend(
            self.inbox.frames[before..]
                .iter()
                .map(|f| f.message.clone()),
        );
    }

    /// Send one message from the ground and collect what comes back in `inbox`.
    pub fn send(&mut self, m: &MavMessage) {
        let bytes = self.ground.encode(self.t, m);
        self.deliver(&bytes);
    }

    /// Drive an exchange to its end (at most 20 000 steps of 50 ms).
    pub fn run<E: Exchange>(&mut self, ex: &mut E) -> Result<E::Output, GcsError> {
        let mut out = Vec::new();
        for _ in 0..20_000 {
            out.clear();
            // As `sepiida gcs` does: with a key, the ground's time every 10 s.
            if let Some(sync) = self.ground.time_sync_due(self.t) {
                self.send(&sync);
            }
            if let Some(r) = ex.step(self.t, &self.inbox, &mut out) {
                self.inbox.clear();
                return r;
            }
            self.inbox.clear();
            for m in &out {
                self.send(m);
            }
            self.pump();
            self.t += 0.05;
        }
        panic!("exchange did not finish");
    }
}

/// A cycle record with the given mode and some numbers, as the flight software makes them.
pub fn record(t_s: f64, mode: GliderMode, events: Vec<Event>) -> CycleRecord {
    CycleRecord {
        t_s,
        mode: mode.kind(),
        step: Some(2),
        pitch: PitchEstimate {
            pitch_rad: -0.3,
            rate_rad_s: 0.02,
            rate_filtered_rad_s: 0.02,
            gyro_bias_rad_s: 0.0,
            validity: Validity::Valid,
        },
        depth: DepthEstimate {
            depth_m: 4.25,
            rate_m_s: 0.12,
            pressure_pa: 143_000.0,
            validity: Validity::Stale,
        },
        reference: Some(PitchReference {
            pitch_rad: -0.35,
            ..PitchReference::default()
        }),
        controller: Some(ControllerKind::Pid),
        terms: ControlTerms {
            p_m: 0.01,
            i_m: 0.002,
            d_m: -0.001,
            ff_m: 0.0,
            demand_m: 0.011,
        },
        mass_command_m: 0.031,
        mass_position_m: Some(0.03),
        bladder_command_m3: 50e-6,
        bladder_volume_m3: Some(48e-6),
        battery_v: Some(11.7),
        missed_deadlines: 3,
        events,
    }
}
