//! Log listing and download over FTP, resumed after a dropped link, bytes identical and
//! readable as a flight log.

use super::common;

use common::{Bench, Dir, record};
use sepiida_link::ftp::{DirEntry, LOG_DIR};
use sepiida_link::{
    DirectoryFiles, FileError, FtpDownload, FtpList, GcsError, Retry, VehicleFiles,
};
use sepiida_log::{FlightLogWriter, LogMeta, read_log};
use std::cell::Cell;
use std::rc::Rc;

/// A real flight log of `n` cycle records.
fn flight_log(n: usize) -> Vec<u8> {
    let meta = LogMeta {
        vehicle: "sepiida-1".into(),
        ..LogMeta::default()
    };
    let mut log = FlightLogWriter::create(std::io::Cursor::new(Vec::new()), &meta).unwrap();
    let ch = log.channel("cycle").unwrap();
    for i in 0..n {
        let t = i as f64 * 0.02;
        log.write(
            ch,
            (t * 1e9) as u64,
            &record(t, sepiida_link::GliderMode::Mission, vec![]),
        )
        .unwrap();
    }
    log.finish().unwrap().into_inner()
}

fn bench_with_logs() -> (Bench, Vec<u8>) {
    let mut b = Bench::new();
    let log = flight_log(300);
    b.files
        .insert("/logs/2026-12-12T10-00-00.mcap", log.clone());
    b.files
        .insert("/logs/2026-12-12T11-00-00.mcap", b"short".to_vec());
    (b, log)
}

#[test]
fn listing_shows_logs_with_sizes() {
    let (mut b, log) = bench_with_logs();
    let t = b.ground.target();
    let list = b
        .run(&mut FtpList::new(t, LOG_DIR, Retry::default()))
        .unwrap();
    assert_eq!(
        list,
        vec![
            DirEntry {
                name: "2026-12-12T10-00-00.mcap".into(),
                size: log.len() as u64,
                is_dir: false
            },
            DirEntry {
                name: "2026-12-12T11-00-00.mcap".into(),
                size: 5,
                is_dir: false
            },
        ]
    );
    let root = b.run(&mut FtpList::new(t, "/", Retry::default())).unwrap();
    assert!(
        root.iter().any(|e| e.is_dir && e.name == "logs"),
        "{root:?}"
    );
}

#[test]
fn listing_spans_several_replies() {
    let mut b = Bench::new();
    for i in 0..40 {
        b.files
            .insert(&format!("/logs/flight-{i:03}.mcap"), vec![0; i]);
    }
    let t = b.ground.target();
    let list = b
        .run(&mut FtpList::new(t, LOG_DIR, Retry::default()))
        .unwrap();
    assert_eq!(list.len(), 40);
    assert_eq!(list[39].name, "flight-039.mcap");
    assert_eq!(list[39].size, 39);
}

#[test]
fn download_resumes_after_a_dropped_link_and_the_bytes_are_identical() {
    let (mut b, log) = bench_with_logs();
    let t = b.ground.target();
    let path = "/logs/2026-12-12T10-00-00.mcap";
    assert!(log.len() > 50 * 239, "the log spans many chunks");

    // Lose some chunks on the way (retries cover them), then lose the link entirely after
    // 30 replies.
    let replies = Rc::new(Cell::new(0u32));
    let r = replies.clone();
    b.drop = Box::new(move |dir, _| {
        if dir == Dir::ToGround {
            r.set(r.get() + 1);
        }
        let n = r.get();
        (dir == Dir::ToGround && n.is_multiple_of(7)) || n > 30
    });
    let retry = Retry {
        timeout_s: 0.2,
        attempts: 3,
    };
    let mut first = FtpDownload::new(t, path, retry);
    let e = b.run(&mut first).unwrap_err();
    assert!(matches!(e, GcsError::NoAnswer { .. }), "{e}");
    let partial = first.received().to_vec();
    assert!(!partial.is_empty() && partial.len() < log.len());
    assert_eq!(&log[..partial.len()], &partial[..]);
    assert_eq!(first.size(), Some(log.len() as u64));

    // The link is back: resume from the bytes we have.
    let sent = replies.get();
    let r = replies.clone();
    b.drop = Box::new(move |dir, _| {
        if dir == Dir::ToGround {
            r.set(r.get() + 1);
        }
        dir == Dir::ToGround && r.get().is_multiple_of(11)
    });
    let have = partial.len();
    let whole = b
        .run(&mut FtpDownload::resume(t, path, partial, retry))
        .unwrap();
    assert_eq!(whole, log, "bytes identical");
    // It did resume: fewer replies than a download from zero needs on the same lossy link
    // (each lost chunk costs the rest of its burst, which is asked for again).
    let resumed = replies.get() - sent;
    let before = replies.get();
    let fresh = b.run(&mut FtpDownload::new(t, path, retry)).unwrap();
    assert_eq!(fresh, log);
    let from_zero = replies.get() - before;
    assert!(
        u64::from(resumed) * (log.len() as u64)
            < u64::from(from_zero) * (log.len() - have) as u64 * 2,
        "resumed with {resumed} replies, {from_zero} from zero ({have} of {} bytes held)",
        log.len()
    );
    assert!(resumed < from_zero, "{resumed} vs {from_zero}");

    let contents = read_log(&whole).unwrap();
    assert!(contents.is_complete());
    assert_eq!(contents.messages.len(), 300);
    assert_eq!(contents.meta.unwrap().vehicle, "sepiida-1");
}

#[test]
fn missing_file_and_too_large_file_are_clear_errors() {
    let (mut b, _) = bench_with_logs();
    let t = b.ground.target();
    let e = b
        .run(&mut FtpDownload::new(
            t,
            "/logs/nope.mcap",
            Retry::default(),
        ))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "download of /logs/nope.mcap refused: FileNotFound"
    );
    let e = b
        .run(
            &mut FtpDownload::new(t, "/logs/2026-12-12T10-00-00.mcap", Retry::default())
                .max_size(1000),
        )
        .unwrap_err();
    assert!(e.to_string().contains("more than the 1000 allowed"), "{e}");
}

#[test]
fn directory_store_serves_only_what_is_under_its_root() {
    let root = std::env::temp_dir().join(format!("sepiida-link-files-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(root.join("logs")).unwrap();
    std::fs::write(root.join("logs/a.mcap"), b"0123456789").unwrap();
    std::fs::write(root.with_extension("secret"), b"no").unwrap();
    let mut files = DirectoryFiles::new(&root);

    let list = files.list("/logs").unwrap();
    assert_eq!(
        list,
        vec![DirEntry {
            name: "a.mcap".into(),
            size: 10,
            is_dir: false
        }]
    );
    let mut buf = [0u8; 4];
    assert_eq!(files.read_at("/logs/a.mcap", 8, &mut buf), Ok(2));
    assert_eq!(&buf[..2], b"89");
    assert_eq!(files.read_at("/logs/a.mcap", 100, &mut buf), Ok(0));
    assert!(matches!(
        files.size("/logs/none"),
        Err(FileError::NotFound(_))
    ));
    for evil in [
        "/../x.secret",
        "/logs/../../etc/passwd",
        "/logs/./a.mcap",
        "/logs\\..\\a",
    ] {
        assert!(
            matches!(files.size(evil), Err(FileError::Protected(_))),
            "{evil}"
        );
    }
    files.write("/mission.toml", b"[mission]").unwrap();
    assert_eq!(
        std::fs::read(root.join("mission.toml")).unwrap(),
        b"[mission]"
    );
    assert!(
        !root.join("mission.part").exists(),
        "written through a temporary file"
    );
    std::fs::remove_dir_all(&root).unwrap();
    std::fs::remove_file(root.with_extension("secret")).unwrap();
}
