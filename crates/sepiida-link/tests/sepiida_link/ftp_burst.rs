//! Item 12: MAVLink FTP BurstReadFile and CalcFileCRC32, and every reply in the request's
//! session. Before, BurstReadFile answered NAK UnknownCommand (so `ftp get` in MAVProxy and
//! pymavlink failed with error 7) and ListDirectory answered in session 0 (so MAVProxy,
//! which routes replies by session, timed out).

use crate::common::Bench;
use sepiida_link::ftp::{FtpError, FtpPayload, crc32, opcode};
use sepiida_link::mavlink::dialects::common::*;

fn request(b: &mut Bench, p: FtpPayload) -> Vec<FtpPayload> {
    b.seen.clear();
    b.send(&MavMessage::FILE_TRANSFER_PROTOCOL(
        FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload: p.encode(),
        },
    ));
    for _ in 0..20 {
        b.t += 0.05;
        b.pump();
    }
    b.seen
        .iter()
        .filter_map(|m| match m {
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => FtpPayload::decode(&f.payload).ok(),
            _ => None,
        })
        .collect()
}

fn file(n: usize) -> Vec<u8> {
    (0..n).map(|i| (i * 7 + i / 300) as u8).collect()
}

#[test]
fn replies_carry_the_requests_session() {
    let mut b = Bench::new();
    b.files.insert("/logs/flight-1.mcap", file(100));
    let r = request(
        &mut b,
        FtpPayload::request(1, 42, opcode::LIST_DIRECTORY, 0, b"/logs"),
    );
    assert_eq!(r.len(), 1);
    assert_eq!((r[0].opcode, r[0].session), (opcode::ACK, 42));
    let r = request(
        &mut b,
        FtpPayload::request(3, 42, opcode::LIST_DIRECTORY, 1, b"/logs"),
    );
    assert_eq!(
        (r[0].opcode, r[0].session),
        (opcode::NAK, 42),
        "EOF in session too"
    );
    let r = request(
        &mut b,
        FtpPayload::request(5, 77, opcode::OPEN_FILE_RO, 0, b"/logs/flight-1.mcap"),
    );
    assert_eq!((r[0].opcode, r[0].session), (opcode::ACK, 77));
    // Reading in a session that is not open: InvalidSession.
    let r = request(
        &mut b,
        FtpPayload::request(7, 76, opcode::READ_FILE, 0, &[0; 10]),
    );
    assert_eq!(r[0].data[0], FtpError::InvalidSession as u8);
    let r = request(
        &mut b,
        FtpPayload::request(9, 77, opcode::READ_FILE, 0, &[0; 10]),
    );
    assert_eq!((r[0].session, r[0].data.as_slice()), (77, &file(100)[..10]));
    let r = request(
        &mut b,
        FtpPayload::request(11, 77, opcode::TERMINATE_SESSION, 0, &[]),
    );
    assert_eq!((r[0].opcode, r[0].session), (opcode::ACK, 77));
}

#[test]
fn a_file_comes_whole_in_bursts_with_the_burst_ends_marked() {
    for size in [0usize, 100, 239 * 32, 239 * 32 + 1, 20_000] {
        let mut b = Bench::new();
        let want = file(size);
        b.files.insert("/logs/flight-1.mcap", want.clone());
        let open = request(
            &mut b,
            FtpPayload::request(1, 3, opcode::OPEN_FILE_RO, 0, b"/logs/flight-1.mcap"),
        );
        assert_eq!(open[0].opcode, opcode::ACK);
        let mut got = Vec::new();
        let mut seq = 3;
        // As MAVProxy does: a burst, and the next from where the last one completed.
        for _ in 0..100 {
            let r = request(
                &mut b,
                FtpPayload::request(seq, 3, opcode::BURST_READ_FILE, got.len() as u32, &[0; 239]),
            );
            seq += 2;
            assert!(!r.is_empty(), "size {size}: a burst answers");
            assert!(
                r.iter()
                    .all(|p| p.req_opcode == opcode::BURST_READ_FILE && p.session == 3)
            );
            let complete: Vec<_> = r.iter().filter(|p| p.burst_complete == 1).collect();
            assert_eq!(complete.len(), 1, "size {size}: one end per burst");
            assert_eq!(r.last().unwrap().burst_complete, 1, "the last one ends it");
            let mut eof = false;
            for p in &r {
                if p.opcode == opcode::ACK {
                    assert_eq!(p.offset as usize, got.len());
                    got.extend_from_slice(&p.data);
                    eof |= p.data.len() < 239;
                } else {
                    assert_eq!(p.data[0], FtpError::Eof as u8);
                    eof = true;
                }
            }
            if eof {
                break;
            }
        }
        assert_eq!(got, want, "size {size}");
    }
}

#[test]
fn the_crc_is_ardupilots_over_the_file_or_its_first_bytes() {
    // The check value of this CRC (the reflected CRC-32 table from seed 0, no inversion),
    // computed independently as Python's zlib.crc32(b"123456789", 0xffffffff) ^ 0xffffffff.
    assert_eq!(crc32(0, b"123456789"), 0x2DFD_2D88);
    assert_eq!(crc32(crc32(0, b"1234"), b"56789"), 0x2DFD_2D88, "it chains");

    let mut b = Bench::new();
    let data = file(100_000);
    b.files.insert("/logs/flight-1.mcap", data.clone());
    let mut seq = 1;
    let mut crc_of = |b: &mut Bench, len: u32| {
        seq += 2;
        let r = request(
            b,
            FtpPayload::request(seq, 9, opcode::CALC_FILE_CRC32, len, b"/logs/flight-1.mcap"),
        );
        assert_eq!(r.len(), 1, "{r:?}");
        assert_eq!(r[0].session, 9);
        r[0].clone()
    };
    let whole = crc_of(&mut b, 0);
    assert_eq!(whole.data, crc32(0, &data).to_le_bytes());
    let prefix = crc_of(&mut b, 12_345);
    assert_eq!(prefix.data, crc32(0, &data[..12_345]).to_le_bytes());
    let longer = crc_of(&mut b, 100_001);
    assert_eq!(
        (longer.opcode, longer.data[0]),
        (opcode::NAK, FtpError::Eof as u8)
    );
}
