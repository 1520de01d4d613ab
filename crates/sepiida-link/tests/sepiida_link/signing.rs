//! Message signing: unsigned, wrongly signed and replayed commands are refused, signed ones
//! accepted; signatures checked against an independent SHA-256 and against the `mavlink`
//! crate's own signing; key files and the signature clock.

use super::common;

use common::{Bench, HOLD_MISSION, key};
use sepiida_fsw::Mission;
use sepiida_fsw::ModeKind;
use sepiida_link::mapping::chars;
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::mavlink::{
    MavHeader, MavlinkReader, MavlinkVersion, SigningConfig, SigningData, write_v2_msg,
    write_v2_msg_signed,
};
use sepiida_link::signing::RESUME_STEP_S;
use sepiida_link::{
    GroundConfig, GroundLink, Inbox, ParamSet, Retry, SignatureClock, SigningKey, SigningSetup,
    VehicleConfig, VehicleLink,
};

/// SHA-256 (FIPS 180-4), written here so the signature check does not trust the code under
/// test or its dependency.
fn sha256(data: &[u8]) -> [u8; 32] {
    const K: [u32; 64] = [
        0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
        0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
        0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
        0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
        0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
        0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
        0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
        0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
        0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
        0xc67178f2,
    ];
    let mut h: [u32; 8] = [
        0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab,
        0x5be0cd19,
    ];
    let mut msg = data.to_vec();
    msg.push(0x80);
    while msg.len() % 64 != 56 {
        msg.push(0);
    }
    msg.extend_from_slice(&((data.len() as u64) * 8).to_be_bytes());
    for block in msg.chunks(64) {
        let mut w = [0u32; 64];
        for i in 0..16 {
            w[i] = u32::from_be_bytes([
                block[4 * i],
                block[4 * i + 1],
                block[4 * i + 2],
                block[4 * i + 3],
            ]);
        }
        for i in 16..64 {
            let s0 = w[i - 15].rotate_right(7) ^ w[i - 15].rotate_right(18) ^ (w[i - 15] >> 3);
            let s1 = w[i - 2].rotate_right(17) ^ w[i - 2].rotate_right(19) ^ (w[i - 2] >> 10);
            w[i] = w[i - 16]
                .wrapping_add(s0)
                .wrapping_add(w[i - 7])
                .wrapping_add(s1);
        }
        let mut v = h;
        for i in 0..64 {
            let s1 = v[4].rotate_right(6) ^ v[4].rotate_right(11) ^ v[4].rotate_right(25);
            let ch = (v[4] & v[5]) ^ (!v[4] & v[6]);
            let t1 = v[7]
                .wrapping_add(s1)
                .wrapping_add(ch)
                .wrapping_add(K[i])
                .wrapping_add(w[i]);
            let s0 = v[0].rotate_right(2) ^ v[0].rotate_right(13) ^ v[0].rotate_right(22);
            let maj = (v[0] & v[1]) ^ (v[0] & v[2]) ^ (v[1] & v[2]);
            let t2 = s0.wrapping_add(maj);
            v = [
                t1.wrapping_add(t2),
                v[0],
                v[1],
                v[2],
                v[3].wrapping_add(t1),
                v[4],
                v[5],
                v[6],
            ];
        }
        for i in 0..8 {
            h[i] = h[i].wrapping_add(v[i]);
        }
    }
    let mut out = [0u8; 32];
    for i in 0..8 {
        out[4 * i..4 * i + 4].copy_from_slice(&h[i].to_be_bytes());
    }
    out
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn start_cmd() -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_MISSION_START,
        target_system: 1,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    })
}

fn gcs_header() -> MavHeader {
    MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    }
}

/// A frame signed by the `mavlink` crate's own signing code.
fn signed_by_mavlink_crate(k: &SigningKey, link_id: u8, msg: &MavMessage) -> Vec<u8> {
    let sd = SigningData::from_config(SigningConfig::new(*k.bytes(), link_id, true, false));
    let mut buf = Vec::new();
    write_v2_msg_signed(&mut buf, gcs_header(), msg, Some(&sd)).unwrap();
    buf
}

fn signed_bench_with_mission() -> Bench {
    let mut b = Bench::signed_synced();
    let m = Mission::from_toml_str(HOLD_MISSION, b.fsw.vehicle(), b.fsw.params().values()).unwrap();
    b.fsw.load_mission(m).unwrap();
    b
}

fn ack(b: &Bench) -> Option<MavResult> {
    b.seen.iter().find_map(|m| match m {
        MavMessage::COMMAND_ACK(a) => Some(a.result),
        _ => None,
    })
}

#[test]
fn independent_sha256_matches_the_fips_vector() {
    assert_eq!(
        hex(&sha256(b"abc")),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
}

#[test]
fn our_signature_is_the_first_48_bits_of_sha256_of_key_header_payload_crc_link_ts() {
    let setup = SigningSetup {
        key: key(),
        link_id: 3,
        clock: SignatureClock::starting_at(0x0123_4567_89ab),
    };
    let mut ground = GroundLink::new(GroundConfig {
        signing: Some(setup),
        ..GroundConfig::default()
    });
    let frame = ground.encode(0.0, &start_cmd());
    // Layout: 10 header bytes, payload, CRC (2), link id, timestamp (6), signature (6).
    let len = frame[1] as usize;
    assert_eq!(frame[0], 0xFD);
    assert_eq!(frame[2] & 1, 1, "IFLAG_SIGNED");
    assert_eq!(frame.len(), 10 + len + 2 + 13);
    let sig_at = 10 + len + 2;
    assert_eq!(frame[sig_at], 3, "link id");
    assert_eq!(
        &frame[sig_at + 1..sig_at + 7],
        &[0xab, 0x89, 0x67, 0x45, 0x23, 0x01],
        "timestamp LE"
    );
    let mut input = key().bytes().to_vec();
    input.extend_from_slice(&frame[..sig_at + 7]);
    assert_eq!(&frame[sig_at + 7..], &sha256(&input)[..6]);
}

#[test]
fn mavlink_crate_and_we_agree_on_signatures_both_ways() {
    // Ours, verified by the mavlink crate's reader.
    let setup = SigningSetup {
        key: key(),
        link_id: 0,
        clock: SignatureClock::from_unix_s(common::unix_now()),
    };
    let mut link = VehicleLink::new(VehicleConfig {
        signing: Some(setup),
        ..VehicleConfig::default()
    });
    let bytes = link.encode(
        0.0,
        &sepiida_link::mapping::heartbeat(sepiida_link::GliderMode::Idle),
    );
    let sd = SigningData::from_config(SigningConfig::new(*key().bytes(), 0, false, false));
    let mut r = MavlinkReader::new(std::io::Cursor::new(bytes));
    let (_, msg) = r
        .read_message_signed::<MavMessage>(MavlinkVersion::V2, Some(&sd))
        .unwrap();
    assert!(matches!(msg, MavMessage::HEARTBEAT(_)));

    // Theirs, accepted by the vehicle: the signed start command starts the mission.
    let mut b = signed_bench_with_mission();
    b.deliver(&signed_by_mavlink_crate(&key(), 9, &start_cmd()));
    assert_eq!(ack(&b), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(b.fsw.mode().kind(), ModeKind::Mission);
}

#[test]
fn unsigned_command_is_refused_with_a_reason() {
    let mut b = signed_bench_with_mission();
    let mut bytes = Vec::new();
    write_v2_msg(&mut bytes, gcs_header(), &start_cmd()).unwrap();
    b.deliver(&bytes);
    assert_eq!(ack(&b), Some(MavResult::MAV_RESULT_DENIED));
    assert_eq!(b.fsw.mode().kind(), ModeKind::Idle);
    assert_eq!(b.link.stats().unsigned_refused, 1);
    assert_eq!(
        b.ground.view().texts.back().unwrap().text,
        "signing required: unsigned COMMAND refused"
    );
}

#[test]
fn wrong_key_is_dropped() {
    let mut b = signed_bench_with_mission();
    let other = SigningKey::from_bytes([7; 32]);
    b.deliver(&signed_by_mavlink_crate(&other, 0, &start_cmd()));
    assert_eq!(ack(&b), None, "no answer to a forgery");
    assert_eq!(b.fsw.mode().kind(), ModeKind::Idle);
    assert_eq!(b.link.stats().bad_signatures, 1);
}

#[test]
fn replayed_frames_are_dropped() {
    let mut b = signed_bench_with_mission();
    let set = |v: f32| {
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: v,
            target_system: 1,
            target_component: 1,
            param_id: chars("PIT_KP"),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        })
    };
    let first = b.ground.encode(b.t, &set(0.2));
    b.deliver(&first);
    assert_eq!(b.fsw.params().get("PIT_KP"), Some(0.2));
    b.t += 0.1;
    let second = b.ground.encode(b.t, &set(0.25));
    b.deliver(&second);
    assert_eq!(b.fsw.params().get("PIT_KP"), Some(0.25));
    // Someone on the network replays the first set.
    b.deliver(&first);
    assert_eq!(b.fsw.params().get("PIT_KP"), Some(0.25));
    assert_eq!(b.link.stats().replayed, 1);
    // And the start command twice: the replay does nothing more.
    let start = signed_by_mavlink_crate(&key(), 4, &start_cmd());
    b.deliver(&start);
    assert_eq!(b.fsw.mode().kind(), ModeKind::Mission);
    b.deliver(&start);
    assert_eq!(b.link.stats().replayed, 2);
}

#[test]
fn a_new_stream_an_hour_behind_the_vehicle_clock_is_refused() {
    let mut b = signed_bench_with_mission();
    // The vehicle has seen the ground's time (its heartbeat).
    let mut old_ground = GroundLink::new(GroundConfig {
        system_id: 254,
        signing: Some(SigningSetup {
            key: key(),
            link_id: 1,
            clock: SignatureClock::from_unix_s(common::unix_now() - 3600.0),
        }),
        ..GroundConfig::default()
    });
    let stale = old_ground.encode(0.0, &start_cmd());
    b.deliver(&stale);
    assert_eq!(
        b.link.stats().replayed,
        1,
        "too old counts with the replays"
    );
}

#[test]
fn the_ground_accepts_the_vehicle_once_the_vehicle_has_heard_its_time() {
    // Fresh boot: the vehicle's clock is its persisted time (here 0 + the resume step), far
    // behind the ground's real clock, so its signed frames look years old.
    let mut b = Bench::signed();
    let read = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: 1,
        target_system: 1,
        target_component: 1,
        param_id: chars(""),
    });
    // An unsigned read (allowed) tells the vehicle nothing about the time.
    let mut unsigned = Vec::new();
    write_v2_msg(&mut unsigned, gcs_header(), &read).unwrap();
    b.deliver(&unsigned);
    assert_eq!(b.ground.stats().frames_in, 0);
    assert_eq!(b.ground.stats().replayed, 1, "refused as too old");
    // Its signed heartbeat is stamped far ahead of the vehicle's clock: refused (the
    // vehicle does not jump to any key holder's time)…
    let hb = b.ground.heartbeat_due(0.0).unwrap();
    b.send(&hb);
    assert_eq!(b.link.stats().future, 1);
    // … but its time sync (SYSTEM_TIME, signed, agreeing with its signature time) moves the
    // vehicle's clock up, and from then on the vehicle signs with timestamps the ground
    // accepts.
    let sync = b.ground.time_sync_due(0.0).unwrap();
    b.send(&sync);
    b.deliver(&unsigned);
    assert_eq!(b.ground.stats().frames_in, 1);
}

#[test]
fn signed_exchanges_work_end_to_end() {
    let mut b = Bench::signed();
    let t = b.ground.target();
    assert_eq!(
        b.run(&mut ParamSet::new(t, "PIT_KP", 0.4, Retry::default())),
        Ok(0.4)
    );
    // The vehicle signed its answers and the ground verified them.
    assert_eq!(b.ground.stats().bad_signatures, 0);
    assert!(b.ground.stats().frames_in > 0);
    assert!(b.link.signature_timestamp().unwrap() > 0);
}

#[test]
fn unsigned_reads_are_answered_unless_configured_off() {
    let list = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    });
    let mut bytes = Vec::new();
    write_v2_msg(&mut bytes, gcs_header(), &list).unwrap();
    let mut b = Bench::signed_synced();
    b.deliver(&bytes);
    assert!(
        b.seen
            .iter()
            .any(|m| matches!(m, MavMessage::PARAM_VALUE(_)))
    );

    let strict = VehicleConfig {
        signing: Some(SigningSetup {
            key: key(),
            link_id: 0,
            clock: SignatureClock::resume(0),
        }),
        allow_unsigned_reads: false,
        ..VehicleConfig::default()
    };
    let mut link = VehicleLink::new(strict);
    let mut fsw = common::fsw();
    let mut files = sepiida_link::MemoryFiles::new();
    let mut out = Vec::new();
    link.receive(0.0, &bytes, &mut fsw, &mut files, &mut out);
    let mut streamed = Vec::new();
    link.poll(1.0, &fsw, &mut files, &mut streamed);
    assert!(out.is_empty() && streamed.is_empty(), "no answer at all");
    let mut ground = GroundLink::new(GroundConfig::default());
    let mut inbox = Inbox::default();
    for d in &out {
        ground.receive(0.0, d, &mut inbox);
    }
    assert!(
        !inbox
            .frames
            .iter()
            .any(|f| matches!(f.message, MavMessage::PARAM_VALUE(_)))
    );
    assert_eq!(link.stats().unsigned_refused, 1);
}

#[test]
fn unsigned_ground_heartbeat_does_not_count() {
    let mut b = Bench::signed();
    let hb = b.ground.heartbeat_due(0.0).unwrap();
    let mut bytes = Vec::new();
    write_v2_msg(&mut bytes, gcs_header(), &hb).unwrap();
    b.deliver(&bytes);
    assert_eq!(b.link.stats().unsigned_refused, 1);
    let signed = b.ground.encode(0.0, &hb);
    b.deliver(&signed);
    assert_eq!(b.link.stats().unsigned_refused, 1);
}

#[test]
fn key_files_are_hex_and_private() {
    let k = SigningKey::generate().unwrap();
    assert_ne!(k, SigningKey::generate().unwrap());
    assert_eq!(SigningKey::from_hex(&k.to_hex()).unwrap(), k);
    assert_eq!(
        SigningKey::from_hex(&format!("  {}\n", k.to_hex().to_uppercase())).unwrap(),
        k
    );
    assert_eq!(
        format!("{k:?}"),
        "SigningKey(…)",
        "Debug never shows the key"
    );
    let e = SigningKey::from_hex("abc").unwrap_err().to_string();
    assert_eq!(
        e,
        "a signing key is 64 hexadecimal digits (32 bytes); got 3 characters"
    );
    let e = SigningKey::from_hex(&"g".repeat(64))
        .unwrap_err()
        .to_string();
    assert!(e.contains("character 1 is not a hexadecimal digit"), "{e}");

    let path = std::env::temp_dir().join(format!("sepiida-key-{}.hex", std::process::id()));
    std::fs::write(&path, "old").unwrap();
    k.save(&path).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        assert_eq!(
            std::fs::metadata(&path).unwrap().permissions().mode() & 0o777,
            0o600
        );
    }
    assert_eq!(SigningKey::load(&path).unwrap(), k);
    std::fs::remove_file(&path).unwrap();
    let e = SigningKey::load(&path).unwrap_err().to_string();
    assert!(e.starts_with("key file "), "{e}");
}

#[test]
fn signature_clock_is_monotonic_and_resumes_past_the_persisted_time() {
    let mut c = SignatureClock::resume(1_000);
    let a = c.stamp(10.0);
    assert_eq!(a, 1_000 + RESUME_STEP_S * 100_000);
    assert_eq!(
        c.floor(),
        a,
        "nothing at or below the resumed time is accepted"
    );
    // Same instant: still strictly increasing.
    assert_eq!(c.stamp(10.0), a + 1);
    // 2 s later: 200 000 ticks later.
    assert_eq!(c.stamp(12.0), a + 200_000);
    // A peer ahead of us pulls the clock forward; never back.
    c.observe(a + 10_000_000, 12.0);
    assert_eq!(c.stamp(12.0), a + 10_000_000 + 1);
    c.observe(5, 13.0);
    assert!(c.stamp(13.0) >= a + 10_000_000 + 100_000);
    assert_eq!(c.last(), c.now(13.0));
    // The Unix epoch of 2015.
    assert_eq!(
        SignatureClock::from_unix_s(1_420_070_401.0).now(0.0),
        100_000
    );
}
