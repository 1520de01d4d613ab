//! A byte stream with garbage, truncated, corrupted, unknown and malformed frames: the good
//! frames come through, every bad one is counted, nothing panics.

use super::common;

use sepiida_link::frame::MAX_FRAME_LEN;
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::mavlink::{MavHeader, MessageData, calculate_crc, write_v1_msg, write_v2_msg};
use sepiida_link::{Decoder, Frame};

fn hdr() -> MavHeader {
    MavHeader {
        system_id: 255,
        component_id: 190,
        sequence: 0,
    }
}

fn v2(msg: &MavMessage) -> Vec<u8> {
    let mut b = Vec::new();
    write_v2_msg(&mut b, hdr(), msg).unwrap();
    b
}

fn stamp(n: u64) -> MavMessage {
    MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA {
        time_unix_usec: n,
        time_boot_ms: 0,
    })
}

/// A MAVLink 2 frame with a valid CRC for `id` (using `extra` as CRC_EXTRA) and `payload`.
fn raw_v2(flags: u8, id: u32, payload: &[u8], extra: u8) -> Vec<u8> {
    let mut f = vec![0xFD, payload.len() as u8, flags, 0, 0, 255, 190];
    f.extend_from_slice(&id.to_le_bytes()[..3]);
    f.extend_from_slice(payload);
    let crc = calculate_crc(&f[1..], extra);
    f.extend_from_slice(&crc.to_le_bytes());
    f
}

fn decode_all(stream: &[u8], chunk: usize) -> (Vec<Frame>, Decoder) {
    let mut d = Decoder::default();
    let mut frames = Vec::new();
    for c in stream.chunks(chunk.max(1)) {
        d.push(c, 0.0, None, &mut frames);
        assert!(d.buffered() < MAX_FRAME_LEN);
    }
    (frames, d)
}

#[test]
fn good_frames_survive_a_stream_of_bad_ones_and_each_kind_is_counted() {
    let mut s = Vec::new();
    s.extend_from_slice(b"garbage \x00\x01\x02 no marker here");
    s.extend(v2(&stamp(1)));
    // Truncated: the first half of a frame, then the next frame starts.
    let t = v2(&stamp(99));
    s.extend_from_slice(&t[..t.len() / 2]);
    s.extend(v2(&stamp(2)));
    // Bad CRC.
    let mut bad = v2(&stamp(98));
    bad[12] ^= 0xFF;
    s.extend(bad);
    s.extend(v2(&stamp(3)));
    // An id no dialect here knows.
    s.extend(raw_v2(0, 0xABCDE, &[1, 2, 3], 0));
    s.extend(v2(&stamp(4)));
    // An incompatibility flag we do not implement.
    s.extend(raw_v2(0x02, 2, &[0; 12], SYSTEM_TIME_DATA::EXTRA_CRC));
    s.extend(v2(&stamp(5)));
    // Good CRC, but the command is not a MAV_CMD value.
    let mut payload = vec![0u8; 33];
    payload[28..30].copy_from_slice(&65_000u16.to_le_bytes());
    s.extend(raw_v2(0, 76, &payload, COMMAND_LONG_DATA::EXTRA_CRC));
    s.extend(v2(&stamp(6)));
    // A payload longer than this dialect's message: a newer version with extension fields.
    // MAVLink 2 asks receivers to take the fields they know, so it is delivered (as 0).
    s.extend(raw_v2(0, 2, &[0; 40], SYSTEM_TIME_DATA::EXTRA_CRC));
    // MAVLink 1 is understood too.
    let mut v1 = Vec::new();
    write_v1_msg(&mut v1, hdr(), &stamp(7)).unwrap();
    s.extend(v1);
    // A zero-length v2 frame header right at the end, cut short.
    s.extend_from_slice(&[0xFD, 0x00]);

    for chunk in [1, 7, 64, s.len()] {
        let (frames, d) = decode_all(&s, chunk);
        let stamps: Vec<u64> = frames
            .iter()
            .filter_map(|f| match &f.message {
                MavMessage::SYSTEM_TIME(p) => Some(p.time_unix_usec),
                _ => None,
            })
            .collect();
        assert_eq!(stamps, vec![1, 2, 3, 4, 5, 6, 0, 7], "chunk {chunk}");
        let st = d.stats();
        assert_eq!(st.unknown_messages, 1, "chunk {chunk}");
        assert_eq!(st.unsupported_flags, 1, "chunk {chunk}");
        assert_eq!(st.malformed, 1, "chunk {chunk}");
        assert!(
            st.crc_errors >= 2,
            "the corrupted and the truncated frame: {st:?}"
        );
        assert!(st.garbage_bytes > 0);
        assert_eq!(st.bytes_in, s.len() as u64);
        assert_eq!(d.buffered(), 2, "the cut-off header waits for more bytes");
    }
}

#[test]
fn a_datagram_ending_in_a_partial_frame_counts_it_truncated() {
    let mut d = Decoder::default();
    let mut frames = Vec::new();
    let f = v2(&stamp(1));
    let mut dg = f.clone();
    dg.extend_from_slice(&f[..5]);
    d.push_datagram(&dg, 0.0, None, &mut frames);
    assert_eq!(frames.len(), 1);
    assert_eq!(d.stats().truncated, 1);
    assert_eq!(d.buffered(), 0);
    // The next datagram starts clean.
    d.push_datagram(&f, 0.0, None, &mut frames);
    assert_eq!(frames.len(), 2);
}

#[test]
fn an_endless_run_of_markers_never_grows_the_buffer() {
    let mut d = Decoder::default();
    let mut frames = Vec::new();
    // 0xFD 0xFF …: every marker announces a 255-byte payload that never comes right.
    let flood: Vec<u8> = (0..1_000_000u32)
        .map(|i| if i.is_multiple_of(2) { 0xFD } else { 0xFF })
        .collect();
    for c in flood.chunks(4096) {
        d.push(c, 0.0, None, &mut frames);
        assert!(d.buffered() < MAX_FRAME_LEN);
    }
    assert!(frames.is_empty());
}

#[test]
fn the_vehicle_link_shrugs_off_bad_input() {
    let mut b = common::Bench::new();
    let mut s = b"\xFD\xFF\xFF\xFF".to_vec();
    s.extend(raw_v2(0, 0xABCDE, &[9; 9], 0));
    s.extend(v2(&MavMessage::PARAM_REQUEST_READ(
        PARAM_REQUEST_READ_DATA {
            param_index: 30_000,
            target_system: 1,
            target_component: 1,
            param_id: sepiida_link::mapping::chars(""),
        },
    )));
    // FTP with a size field larger than the data area.
    let mut ftp = [0u8; 251];
    ftp[3] = 5;
    ftp[4] = 250;
    s.extend(v2(&MavMessage::FILE_TRANSFER_PROTOCOL(
        FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: ftp,
        },
    )));
    b.deliver(&s);
    let st = b.link.stats();
    assert_eq!(st.unknown_messages, 1);
    assert_eq!(st.frames_in, 2);
    let text = b.ground.view().texts.back().unwrap();
    assert_eq!(
        text.text,
        format!(
            "no parameter with index 30000 (count {})",
            sepiida_fsw::params::SPECS.len()
        )
    );
    assert!(b.seen.iter().any(|m| matches!(m, MavMessage::FILE_TRANSFER_PROTOCOL(f) if f.payload[3] == 129 && f.payload[12] == 3)),
        "NAK InvalidDataSize");
}
