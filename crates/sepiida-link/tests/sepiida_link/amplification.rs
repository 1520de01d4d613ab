//! Item 2: replies go to the requester only, a parameter list is streamed at a bounded
//! rate, and a repeated request restarts the stream instead of adding one. Before, every
//! PARAM_REQUEST_LIST was answered at once with the whole list, sent to every peer and to
//! the configured ground station: a flood of 22 k requests made 740 k frames per destination.

use super::{decode, param_list, param_values, unsigned};
use crate::common::{self, key, unix_now};
use sepiida_link::ftp::{FtpPayload, MemoryFiles, opcode};
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::{
    GroundConfig, GroundLink, LinkBudget, SignatureClock, SigningSetup, VehicleConfig, VehicleLink,
};

/// Peers named by a number, as the host names them by address.
type Peer = u8;

struct Host {
    link: VehicleLink<Peer>,
    fsw: sepiida_fsw::FlightSoftware,
    files: MemoryFiles,
}

impl Host {
    fn new(config: VehicleConfig) -> Self {
        Self {
            link: VehicleLink::with_peers(config),
            fsw: common::fsw(),
            files: MemoryFiles::new(),
        }
    }

    /// A datagram from `peer`: the immediate replies (to `peer`).
    fn receive(&mut self, t: f64, peer: Peer, datagram: &[u8]) -> Vec<MavMessage> {
        let mut out = Vec::new();
        self.link
            .receive_from(t, peer, datagram, &mut self.fsw, &mut self.files, &mut out);
        out.iter().flat_map(|b| decode(b)).collect()
    }

    /// What the streams send between `t0` and `t1`, polled every 20 ms.
    fn poll(&mut self, t0: f64, t1: f64) -> Vec<(Peer, MavMessage)> {
        let mut out = Vec::new();
        let mut t = t0;
        while t <= t1 {
            self.link.poll(t, &self.fsw, &mut self.files, &mut out);
            t += 0.02;
        }
        out.into_iter()
            .flat_map(|(p, b)| decode(&b).into_iter().map(move |m| (p, m)))
            .collect()
    }
}

#[test]
fn a_parameter_list_goes_to_the_requester_only_and_a_repeat_restarts_it() {
    // A small burst, so that the list is still running when it is asked for again.
    let mut h = Host::new(VehicleConfig {
        budget: LinkBudget {
            stream_burst: 10.0,
            ..LinkBudget::default()
        },
        ..VehicleConfig::default()
    });
    let n = sepiida_fsw::params::SPECS.len();
    // Peer 2 is heard too (a heartbeat), but asks for nothing.
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        ..HEARTBEAT_DATA::DEFAULT
    });
    h.receive(0.0, 2, &unsigned(0, &hb));
    assert!(h.receive(0.0, 1, &unsigned(1, &param_list())).is_empty());
    let first = h.poll(0.0, 0.0);
    assert_eq!(first.len(), 10, "a bounded burst first");
    // Asked again mid-list: the list starts over, once.
    h.receive(0.0, 1, &unsigned(2, &param_list()));
    let rest = h.poll(0.02, 2.0);
    assert!(rest.iter().all(|(p, _)| *p == 1), "only the requester");
    assert!(first.iter().all(|(p, _)| *p == 1), "only the requester");
    assert_eq!(param_values(rest.iter().map(|(_, m)| m)), n);
    assert_eq!(h.link.active_streams(), 0);
}

#[test]
fn a_flood_of_list_requests_costs_one_list_per_request_stream_not_one_per_request() {
    let mut h = Host::new(VehicleConfig::default());
    let req = unsigned(0, &param_list());
    let mut sent_frames = 0usize;
    let mut t = 0.0;
    let mut requests = 0;
    // Two seconds of 1000 requests a second from four ports.
    for _ in 0..2000 {
        for peer in 1..=4u8 {
            h.receive(t, peer, &req);
            requests += 1;
        }
        let mut out = Vec::new();
        h.link.poll(t, &h.fsw, &mut h.files, &mut out);
        sent_frames += out.len();
        t += 0.001;
    }
    let b = LinkBudget::default();
    let most = (b.stream_frames_per_s * 2.0 + b.stream_burst) as usize;
    eprintln!("{requests} list requests: {sent_frames} frames out (stream budget {most})");
    assert!(sent_frames <= most, "{sent_frames} frames out");
    assert!(h.link.active_streams() <= 4);
}

#[test]
fn ftp_replies_and_bursts_go_to_the_requester_only() {
    let mut h = Host::new(VehicleConfig::default());
    h.files.insert("/logs/flight-1.mcap", vec![7; 5000]);
    let ftp = |p: FtpPayload| {
        MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: p.encode(),
        })
    };
    let open = FtpPayload::request(1, 5, opcode::OPEN_FILE_RO, 0, b"/logs/flight-1.mcap");
    let replies = h.receive(0.0, 3, &unsigned(0, &ftp(open)));
    assert_eq!(replies.len(), 1);
    let burst = FtpPayload::request(2, 5, opcode::BURST_READ_FILE, 0, &[0u8; 239]);
    assert!(h.receive(0.0, 3, &unsigned(1, &ftp(burst))).is_empty());
    let streamed = h.poll(0.0, 1.0);
    assert!(!streamed.is_empty());
    assert!(streamed.iter().all(|(p, _)| *p == 3));
}

fn signed_host() -> (Host, GroundLink) {
    let now = unix_now();
    let cfg = VehicleConfig {
        signing: Some(SigningSetup {
            key: key(),
            link_id: 0,
            clock: SignatureClock::from_unix_s(now),
        }),
        ..VehicleConfig::default()
    };
    let ground = GroundLink::new(GroundConfig {
        signing: Some(SigningSetup {
            key: key(),
            link_id: 5,
            clock: SignatureClock::from_unix_s(now),
        }),
        ..GroundConfig::default()
    });
    (Host::new(cfg), ground)
}

#[test]
fn unsigned_requests_never_take_a_signed_requesters_stream() {
    let (mut h, mut ground) = signed_host();
    h.files.insert("/logs/flight-1.mcap", vec![1; 100_000]);
    // The operator (signed, peer 1) downloads a log over LOG_REQUEST_DATA.
    let data = MavMessage::LOG_REQUEST_DATA(LOG_REQUEST_DATA_DATA {
        ofs: 0,
        count: u32::MAX,
        id: 1,
        target_system: 1,
        target_component: 1,
    });
    h.receive(0.0, 1, &ground.encode(0.0, &data));
    assert_eq!(h.link.active_streams(), 1);
    // Twenty ports ask for parameter lists unsigned: they fill the other slots only.
    for peer in 10..30u8 {
        h.receive(0.0, peer, &unsigned(0, &param_list()));
    }
    let streamed = h.poll(0.0, 0.5);
    let to_operator = streamed
        .iter()
        .filter(|(p, m)| *p == 1 && matches!(m, MavMessage::LOG_DATA(_)))
        .count();
    assert!(to_operator > 50, "{to_operator} LOG_DATA to the operator");
}

/// Item 3: a flood past the frame budget cannot crowd out the operator's frames. With a key,
/// a datagram that starts with a signed frame has a lane of its own (so a key holder's first
/// frame gets in while unsigned ports flood), and a peer that proved the key another (so a
/// flood of frames that only look signed cannot crowd it out either).
#[test]
fn floods_past_the_frame_budget_leave_the_key_holders_frames_their_own_lanes() {
    let (mut h, mut ground) = signed_host();
    let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        ..HEARTBEAT_DATA::DEFAULT
    });
    let unsigned_hb = unsigned(0, &hb);
    let frames_from = |h: &mut Host, t: f64, peer: Peer, d: &[u8]| {
        let mut out = Vec::new();
        h.link
            .receive_from(t, peer, d, &mut h.fsw, &mut h.files, &mut out)
            .frames
    };
    // 16 ports, 10 000 unsigned heartbeats in one instant: the budget is gone after 200.
    let mut taken = 0;
    for i in 0..10_000u32 {
        taken += frames_from(&mut h, 0.0, 10 + (i % 16) as u8, &unsigned_hb);
    }
    assert_eq!(taken, LinkBudget::default().frame_burst as usize);
    assert_eq!(
        frames_from(&mut h, 0.0, 9, &unsigned_hb),
        0,
        "budget is gone"
    );
    // The operator's first signed heartbeat, from a new port, still gets in.
    let signed_hb = ground.encode(0.0, &hb);
    assert_eq!(frames_from(&mut h, 0.0, 1, &signed_hb), 1);
    // Frames that only look signed (a wrong signature) empty the second lane…
    let mut fake = ground.encode(0.0, &hb);
    let last = fake.len() - 1;
    fake[last] ^= 0xFF;
    for i in 0..1000u32 {
        assert_eq!(frames_from(&mut h, 0.0, 40 + (i % 16) as u8, &fake), 0);
    }
    let another = GroundLink::new(GroundConfig {
        signing: Some(SigningSetup {
            key: key(),
            link_id: 6,
            clock: SignatureClock::from_unix_s(unix_now()),
        }),
        ..GroundConfig::default()
    })
    .encode(0.0, &hb);
    assert_eq!(
        frames_from(&mut h, 0.0, 2, &another),
        0,
        "a new key holder waits for the second lane to refill"
    );
    // … but the operator, who proved the key, has the first.
    for _ in 0..50 {
        let f = ground.encode(0.0, &hb);
        assert_eq!(frames_from(&mut h, 0.0, 1, &f), 1);
    }
}

/// Item 3 without a key: the host's preferred peer (the configured ground station) has
/// the first lane, so its frames get in whatever other ports send.
#[test]
fn without_a_key_the_preferred_peer_has_a_lane_of_its_own() {
    let mut h = Host::new(VehicleConfig::default());
    h.link.prefer(7);
    let read = unsigned(0, &param_list());
    let mut taken = 0;
    for i in 0..10_000u32 {
        let mut out = Vec::new();
        taken += h
            .link
            .receive_from(
                0.0,
                10 + (i % 16) as u8,
                &read,
                &mut h.fsw,
                &mut h.files,
                &mut out,
            )
            .frames;
    }
    assert_eq!(taken, LinkBudget::default().frame_burst as usize);
    for _ in 0..100 {
        let mut out = Vec::new();
        let r = h
            .link
            .receive_from(0.0, 7, &read, &mut h.fsw, &mut h.files, &mut out);
        assert_eq!(r.frames, 1);
    }
}
