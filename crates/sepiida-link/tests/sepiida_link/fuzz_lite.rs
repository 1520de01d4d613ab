//! Deterministic, bounded fuzzing that runs with every `cargo test`: 200 000 random and
//! mutated frames through the vehicle link (parser, signature check, every handler), and
//! mutated mission texts through the upload validator. The property is "no panic, bounded
//! buffer"; the cargo-fuzz targets in `fuzz/` search the same code without a bound.

use super::common;

use sepiida_link::frame::MAX_FRAME_LEN;
use sepiida_link::mapping::chars;
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::{
    Decoder, GroundConfig, GroundLink, MemoryFiles, SignatureClock, SigningSetup, VehicleConfig,
    VehicleLink, ftp::FtpPayload, mission_from_upload,
};

/// xorshift64*: small, fast, and the same sequence on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Valid frames of every kind the vehicle handles, plain and signed.
fn corpus() -> Vec<Vec<u8>> {
    let msgs = vec![
        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        }),
        MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 1,
            target_component: 1,
            param_id: chars("PIT_KP"),
        }),
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 0.2,
            target_system: 1,
            target_component: 1,
            param_id: chars("PIT_KP"),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_MISSION_START,
            target_system: 1,
            target_component: 1,
            ..COMMAND_LONG_DATA::DEFAULT
        }),
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            param1: 30.0,
            param2: 1000.0,
            target_system: 1,
            target_component: 1,
            ..COMMAND_LONG_DATA::DEFAULT
        }),
        MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: FtpPayload::request(2, 0, 6, 0, b"/mission.toml").encode(),
        }),
        MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: FtpPayload::request(4, 1, 7, 0, common::HOLD_MISSION.as_bytes()).encode(),
        }),
        MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: FtpPayload::request(6, 1, 1, 0, &[]).encode(),
        }),
        MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: FtpPayload::request(8, 0, 4, 0, b"/logs/a.mcap").encode(),
        }),
    ];
    let mut plain = GroundLink::new(GroundConfig::default());
    let mut signed = GroundLink::new(GroundConfig {
        signing: Some(SigningSetup {
            key: common::key(),
            link_id: 1,
            clock: SignatureClock::from_unix_s(common::unix_now()),
        }),
        ..GroundConfig::default()
    });
    let mut out = Vec::new();
    for m in &msgs {
        out.push(plain.encode(0.0, m));
        out.push(signed.encode(0.0, m));
    }
    out
}

fn mutate(rng: &mut Rng, corpus: &[Vec<u8>]) -> Vec<u8> {
    let mut f = corpus[rng.below(corpus.len())].clone();
    match rng.below(6) {
        // Pure noise, sometimes led by a marker.
        0 => {
            let n = rng.below(300);
            f = (0..n).map(|_| rng.next() as u8).collect();
            if !f.is_empty() && rng.below(2) == 0 {
                f[0] = 0xFD;
            }
        }
        // Flip bytes.
        1 | 2 => {
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(f.len());
                f[i] ^= 1 << rng.below(8);
            }
        }
        // Truncate.
        3 => f.truncate(rng.below(f.len())),
        // Overwrite a header field (length, flags, id) with anything.
        4 => {
            let i = 1 + rng.below(9);
            f[i] = rng.next() as u8;
        }
        // Two frames glued, with garbage between.
        _ => {
            let g: Vec<u8> = (0..rng.below(8)).map(|_| rng.next() as u8).collect();
            f.extend(g);
            f.extend(corpus[rng.below(corpus.len())].clone());
        }
    }
    f
}

#[test]
fn two_hundred_thousand_frames_through_the_vehicle_link() {
    let corpus = corpus();
    let mut rng = Rng(0x0005_EED0_F5E9_11DA);
    for signing in [false, true] {
        let config = VehicleConfig {
            signing: signing.then(|| SigningSetup {
                key: common::key(),
                link_id: 0,
                clock: SignatureClock::resume(0),
            }),
            ..VehicleConfig::default()
        };
        let mut link = VehicleLink::new(config);
        let mut fsw = common::fsw();
        let mut files = MemoryFiles::new();
        files.insert("/logs/a.mcap", vec![7; 1000]);
        let mut out = Vec::new();
        let mut streamed = Vec::new();
        let mut stream = Decoder::default();
        let mut frames = Vec::new();
        for i in 0..100_000 {
            let f = mutate(&mut rng, &corpus);
            link.receive(i as f64 * 1e-3, &f, &mut fsw, &mut files, &mut out);
            // Whatever streams the mutations started run too.
            link.poll(i as f64 * 1e-3, &fsw, &mut files, &mut streamed);
            streamed.clear();
            // The same bytes as a stream, split anywhere.
            let cut = rng.below(f.len() + 1);
            stream.push(&f[..cut], 0.0, None, &mut frames);
            stream.push(&f[cut..], 0.0, None, &mut frames);
            assert!(stream.buffered() < MAX_FRAME_LEN);
            frames.clear();
            out.clear();
        }
        let s = link.stats();
        eprintln!("signing {signing}: {s:?}");
        assert!(
            s.frames_in > 10_000,
            "the mutations leave many frames valid"
        );
        assert!(s.crc_errors > 10_000);
        if signing {
            assert!(s.bad_signatures + s.replayed + s.unsigned_refused > 1_000);
        }
    }
}

#[test]
fn twenty_thousand_mutated_missions_through_the_validator() {
    let seeds = [
        common::HOLD_MISSION,
        include_str!("../../../../missions/yo-2-8m.toml"),
        include_str!("../../../../missions/dive-and-surface.toml"),
        include_str!("../../../../missions/pitch-sine-pid.toml"),
    ];
    let fsw = common::fsw();
    for s in seeds {
        assert!(
            mission_from_upload(s.as_bytes(), &fsw).is_ok(),
            "seed must be valid"
        );
    }
    let mut rng = Rng(0xC0FF_EE00_D15E_A5E5);
    let tokens: [&[u8]; 10] = [
        b"=",
        b"[",
        b"]]",
        b"\"",
        b"\n",
        b"-1e308",
        b"nan",
        b"[[step]]\n",
        b"\xff",
        b"99999999999999999999",
    ];
    let (mut ok, mut refused) = (0, 0);
    for _ in 0..20_000 {
        let mut t = seeds[rng.below(seeds.len())].as_bytes().to_vec();
        for _ in 0..1 + rng.below(3) {
            let i = rng.below(t.len());
            match rng.below(4) {
                0 => t[i] = rng.next() as u8,
                1 => {
                    t.remove(i);
                }
                2 => {
                    let tok = tokens[rng.below(tokens.len())];
                    t.splice(i..i, tok.iter().copied());
                }
                _ => {
                    // Digits changed: values out of range.
                    if t[i].is_ascii_digit() {
                        t[i] = b'0' + rng.below(10) as u8;
                    }
                }
            }
        }
        match mission_from_upload(&t, &fsw) {
            Ok(_) => ok += 1,
            Err(m) => {
                assert!(m.starts_with("mission refused: "), "{m}");
                refused += 1;
            }
        }
    }
    eprintln!("missions: {ok} accepted, {refused} refused");
    assert!(refused > 1000 && ok > 100);
}
