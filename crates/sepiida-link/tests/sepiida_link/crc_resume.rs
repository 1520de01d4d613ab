//! Item 13 at the exchange level: [`FtpCrc`] gets the vehicle's CRC of the first bytes of a
//! file, so a ground station can tell a local copy that is the start of the log from one
//! with a byte changed anywhere (before, only the last 239 bytes were compared).

use crate::common::Bench;
use sepiida_link::ftp::crc32;
use sepiida_link::{FtpCrc, FtpDownload, Retry};

#[test]
fn a_local_prefix_is_checked_whole_before_resuming() {
    let mut b = Bench::new();
    let log: Vec<u8> = (0..50_000u32).map(|i| (i % 251) as u8).collect();
    b.files.insert("/logs/flight-1.mcap", log.clone());
    let t = b.ground.target();
    let path = "/logs/flight-1.mcap";

    let good = log[..20_000].to_vec();
    let remote = b
        .run(&mut FtpCrc::new(
            t,
            path,
            good.len() as u64,
            Retry::default(),
        ))
        .unwrap();
    assert_eq!(
        remote,
        Some(crc32(0, &good)),
        "the held prefix is the log's"
    );

    // Four bytes changed at offset 50: far from the end of what is held, so comparing the
    // last chunk again would not see it.
    let mut bad = good.clone();
    bad[50..54].copy_from_slice(&[0xde, 0xad, 0xbe, 0xef]);
    assert_ne!(remote, Some(crc32(0, &bad)), "the corruption is seen");

    // Longer than the log: not its start.
    let longer = b
        .run(&mut FtpCrc::new(t, path, 60_000, Retry::default()))
        .unwrap();
    assert_eq!(longer, None);

    // The verified prefix resumes into the whole log.
    let whole = b
        .run(&mut FtpDownload::resume(t, path, good, Retry::default()))
        .unwrap();
    assert_eq!(whole, log);
}
