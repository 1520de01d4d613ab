//! Item 1: the work of one datagram is bounded whatever its packing. Before, a 4 KiB
//! datagram packed with ~290 PARAM_REQUEST_LIST frames was decoded and answered whole (290
//! lists of 33 values each, to every destination): 50–116 ms of the control thread.

use super::{decode, param_list, param_values, unsigned};
use crate::common;
use sepiida_link::ftp::MemoryFiles;
use sepiida_link::{LinkBudget, VehicleConfig, VehicleLink};

/// A datagram of as many PARAM_REQUEST_LIST frames as fit in 4 KiB.
fn packed_list_requests() -> (Vec<u8>, usize) {
    let mut d = Vec::new();
    let mut n = 0;
    loop {
        let f = unsigned(n as u8, &param_list());
        if d.len() + f.len() > 4096 {
            break;
        }
        d.extend_from_slice(&f);
        n += 1;
    }
    (d, n)
}

#[test]
fn a_packed_datagram_is_examined_only_up_to_the_budget_and_the_rest_counted() {
    let (datagram, n) = packed_list_requests();
    assert!(n > 280, "{n} frames in 4 KiB");
    let mut link = VehicleLink::new(VehicleConfig::default());
    let mut fsw = common::fsw();
    let mut files = MemoryFiles::new();
    let mut out = Vec::new();
    let r = link.receive(0.0, &datagram, &mut fsw, &mut files, &mut out);
    let budget = LinkBudget::default().frames_per_datagram;
    assert_eq!(r.frames, budget);
    assert!(r.over_budget);
    let s = link.stats();
    assert_eq!(s.frames_in, budget as u64);
    assert_eq!(s.over_budget_datagrams, 1);
    assert_eq!(
        s.over_budget_bytes as usize,
        datagram.len() - budget * (datagram.len() / n),
        "everything after the budget is dropped unread"
    );
    // The 32 requests it did read are one list, not 32: nothing is answered at once, one
    // stream runs.
    assert!(out.is_empty());
    assert_eq!(link.active_streams(), 1);
    let mut streamed = Vec::new();
    for i in 0..100 {
        link.poll(i as f64 * 0.02, &fsw, &mut files, &mut streamed);
    }
    let msgs: Vec<_> = streamed.iter().flat_map(|(_, b)| decode(b)).collect();
    assert_eq!(param_values(&msgs), sepiida_fsw::params::SPECS.len());
}

#[test]
fn garbage_full_of_frame_markers_costs_at_most_the_budget_in_checks() {
    // Every ten bytes a MAVLink 2 header of a known message (HEARTBEAT) with a length of
    // 255: a candidate whose CRC must be computed over 265 bytes, and after it fails the
    // parser steps one byte on and finds the next: ~400 CRCs without a bound.
    let mut datagram = Vec::new();
    while datagram.len() < 4096 {
        datagram.extend_from_slice(&[0xFD, 0xFF, 0, 0, 0, 1, 1, 0, 0, 0]);
    }
    let mut link = VehicleLink::new(VehicleConfig::default());
    let mut fsw = common::fsw();
    let mut files = MemoryFiles::new();
    let mut out = Vec::new();
    link.receive(0.0, &datagram, &mut fsw, &mut files, &mut out);
    let s = link.stats();
    let budget = LinkBudget::default().frames_per_datagram as u64;
    assert!(s.crc_errors > 0 && s.crc_errors <= budget, "{s:?}");
    assert_eq!(s.over_budget_datagrams, 1, "{s:?}");
}

#[test]
fn frames_per_second_are_bounded_and_refill_with_link_time() {
    let one = unsigned(0, &param_list());
    let mut link = VehicleLink::new(VehicleConfig::default());
    let mut fsw = common::fsw();
    let mut files = MemoryFiles::new();
    let mut out = Vec::new();
    let b = LinkBudget::default();
    // 10 000 datagrams in the same instant: the burst is examined, the rest is not.
    for _ in 0..10_000 {
        link.receive(0.0, &one, &mut fsw, &mut files, &mut out);
    }
    assert_eq!(link.stats().frames_in, b.frame_burst as u64);
    // A second later the budget has refilled by frames_per_s (up to the burst).
    let before = link.stats().frames_in;
    for _ in 0..10_000 {
        link.receive(1.0, &one, &mut fsw, &mut files, &mut out);
    }
    assert_eq!(
        link.stats().frames_in - before,
        b.frame_burst.min(b.frames_per_s) as u64
    );
    assert_eq!(link.stats().over_budget_datagrams, 20_000 - 2 * 200);
}
