//! Item 11: the LOG_* protocol lists and downloads the flight logs, so a stock client needs
//! no MAVLink FTP for them. Before, LOG_REQUEST_LIST and LOG_REQUEST_DATA got no reply.

use crate::common::Bench;
use sepiida_link::mavlink::dialects::common::*;
use sepiida_link::vehicle::LOG_DATA_LEN;

fn list(b: &mut Bench) -> Vec<LOG_ENTRY_DATA> {
    b.seen.clear();
    b.send(&MavMessage::LOG_REQUEST_LIST(LOG_REQUEST_LIST_DATA {
        start: 0,
        end: 0xffff,
        target_system: 1,
        target_component: 1,
    }));
    for _ in 0..10 {
        b.t += 0.05;
        b.pump();
    }
    b.seen
        .iter()
        .filter_map(|m| match m {
            MavMessage::LOG_ENTRY(e) => Some(e.clone()),
            _ => None,
        })
        .collect()
}

/// LOG_REQUEST_DATA for `count` bytes from `ofs`, and the LOG_DATA that came.
fn data(b: &mut Bench, id: u16, ofs: u32, count: u32) -> Vec<LOG_DATA_DATA> {
    b.seen.clear();
    b.send(&MavMessage::LOG_REQUEST_DATA(LOG_REQUEST_DATA_DATA {
        ofs,
        count,
        id,
        target_system: 1,
        target_component: 1,
    }));
    for _ in 0..200 {
        b.t += 0.05;
        b.pump();
    }
    b.seen
        .iter()
        .filter_map(|m| match m {
            MavMessage::LOG_DATA(d) => Some(d.clone()),
            _ => None,
        })
        .collect()
}

fn bytes(n: usize, seed: u8) -> Vec<u8> {
    (0..n).map(|i| (i as u8).wrapping_mul(31) ^ seed).collect()
}

#[test]
fn logs_are_listed_by_flight_number_and_downloaded_byte_for_byte() {
    let mut b = Bench::new();
    let first = bytes(1000, 1);
    let tenth = bytes(90 * 40, 2); // ends on a chunk boundary
    b.files.insert("/logs/flight-10.mcap", tenth.clone());
    b.files.insert("/logs/flight-2.mcap", first.clone());
    let entries = list(&mut b);
    let got: Vec<(u16, u32, u16, u16)> = entries
        .iter()
        .map(|e| (e.id, e.size, e.num_logs, e.last_log_num))
        .collect();
    // flight-2 before flight-10: numbers, not names.
    assert_eq!(got, [(1, 1000, 2, 2), (2, 3600, 2, 2)]);

    for (id, want) in [(1u16, &first), (2, &tenth)] {
        let chunks = data(&mut b, id, 0, u32::MAX);
        let mut file = Vec::new();
        for c in &chunks {
            assert_eq!(c.id, id);
            assert_eq!(c.ofs as usize, file.len(), "in order");
            file.extend_from_slice(&c.data[..c.count as usize]);
        }
        assert_eq!(&file, want, "log {id}");
        let last = chunks.last().unwrap();
        assert!(
            (last.count as usize) < LOG_DATA_LEN,
            "a short (or empty) last chunk marks the end"
        );
    }
    // A range from the middle (a client filling a gap).
    let part = data(&mut b, 1, 180, 180);
    assert_eq!(part.len(), 2);
    assert_eq!(&part[0].data[..90], &first[180..270]);
}

#[test]
fn no_logs_is_one_entry_with_count_zero_and_an_unknown_id_is_answered() {
    let mut b = Bench::new();
    let entries = list(&mut b);
    assert_eq!(entries.len(), 1);
    assert_eq!((entries[0].num_logs, entries[0].id), (0, 0));
    assert!(data(&mut b, 4, 0, u32::MAX).is_empty());
    assert!(
        b.ground
            .view()
            .texts
            .iter()
            .any(|t| t.text.contains("no log with id 4"))
    );
}

#[test]
fn log_request_end_stops_the_download() {
    let mut b = Bench::new();
    b.files.insert("/logs/flight-1.mcap", bytes(1_000_000, 3));
    b.send(&MavMessage::LOG_REQUEST_DATA(LOG_REQUEST_DATA_DATA {
        ofs: 0,
        count: u32::MAX,
        id: 1,
        target_system: 1,
        target_component: 1,
    }));
    assert_eq!(b.link.active_streams(), 1);
    b.send(&MavMessage::LOG_REQUEST_END(LOG_REQUEST_END_DATA {
        target_system: 1,
        target_component: 1,
    }));
    assert_eq!(b.link.active_streams(), 0);
}
