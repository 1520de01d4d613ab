//! Mission upload (validated on the vehicle before it is accepted) and download, over FTP.

use super::common;

use common::{Bench, Dir, HOLD_MISSION};
use sepiida_fsw::ModeKind;
use sepiida_link::ftp::MISSION_PATH;
use sepiida_link::mavlink::dialects::common::MavSeverity;
use sepiida_link::{Command, FtpDownload, FtpUpload, GcsError, Retry};

/// A mission longer than one FTP chunk (239 bytes), so the upload takes several writes.
fn long_mission() -> String {
    format!(
        "# {}\n{HOLD_MISSION}",
        "padding so the text spans several FTP chunks. ".repeat(12)
    )
}

#[test]
fn upload_accepted_loads_and_stores_the_mission_and_it_downloads_identically() {
    let mut b = Bench::new();
    let t = b.ground.target();
    let text = long_mission();
    assert!(text.len() > 2 * 239);
    b.run(&mut FtpUpload::new(
        t,
        MISSION_PATH,
        text.clone().into_bytes(),
        Retry::default(),
    ))
    .unwrap();
    assert_eq!(b.files.get(MISSION_PATH), Some(text.as_bytes()));
    let loaded = b.ground.view().texts.back().unwrap();
    assert_eq!(loaded.text, "mission hold loaded (1 steps)");
    // It is loaded: it starts.
    b.run(&mut Command::start_mission(t, Retry::default()))
        .unwrap();
    assert_eq!(b.fsw.mode().kind(), ModeKind::Mission);

    let back = b
        .run(&mut FtpDownload::new(t, MISSION_PATH, Retry::default()))
        .unwrap();
    assert_eq!(back, text.as_bytes());
}

#[test]
fn upload_refused_returns_the_validation_message_and_changes_nothing() {
    let mut b = Bench::new();
    let t = b.ground.target();
    let bad = HOLD_MISSION.replace("pitch_deg = 10", "pitch_deg = 95");
    let e = b
        .run(&mut FtpUpload::new(
            t,
            MISSION_PATH,
            bad.into_bytes(),
            Retry::default(),
        ))
        .unwrap_err();
    let GcsError::FtpRefused { text: reason, .. } = &e else {
        panic!("{e}")
    };
    assert!(
        reason.starts_with("mission refused: `step[0].pitch_deg` = 95 is not allowed"),
        "{reason}"
    );
    // The same message as STATUSTEXT, for a GCS that only shows those (in ASCII there:
    // `±` spelt `+/-`).
    let text = b.ground.view().texts.back().unwrap();
    assert_eq!(text.severity, MavSeverity::MAV_SEVERITY_ERROR);
    assert_eq!(text.text, sepiida_link::mapping::ascii_safe(reason));
    assert!(text.text.is_ascii(), "{}", text.text);
    assert_eq!(b.files.get(MISSION_PATH), None);
    let e = b
        .run(&mut Command::start_mission(t, Retry::default()))
        .unwrap_err();
    assert!(e.to_string().contains("no mission loaded"), "{e}");

    // Not TOML, and not UTF-8.
    let e = b
        .run(&mut FtpUpload::new(
            t,
            MISSION_PATH,
            b"[mission\nname=".to_vec(),
            Retry::default(),
        ))
        .unwrap_err();
    assert!(
        e.to_string().contains("mission refused: TOML parse error"),
        "{e}"
    );
    let e = b
        .run(&mut FtpUpload::new(
            t,
            MISSION_PATH,
            vec![0xff, 0xfe, 0x00],
            Retry::default(),
        ))
        .unwrap_err();
    assert!(e.to_string().contains("not UTF-8"), "{e}");
}

#[test]
fn upload_while_a_mission_runs_is_refused() {
    let mut b = Bench::new();
    let t = b.ground.target();
    b.run(&mut FtpUpload::new(
        t,
        MISSION_PATH,
        HOLD_MISSION.into(),
        Retry::default(),
    ))
    .unwrap();
    b.run(&mut Command::start_mission(t, Retry::default()))
        .unwrap();
    let e = b
        .run(&mut FtpUpload::new(
            t,
            MISSION_PATH,
            HOLD_MISSION.into(),
            Retry::default(),
        ))
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("mission refused: not possible while MISSION"),
        "{e}"
    );
}

#[test]
fn upload_survives_lost_frames_both_ways() {
    let mut b = Bench::new();
    let t = b.ground.target();
    let mut n = 0u32;
    b.drop = Box::new(move |dir, _| {
        n += 1;
        // Lose every third frame to the vehicle and every fourth back.
        (dir == Dir::ToVehicle && n.is_multiple_of(3))
            || (dir == Dir::ToGround && n.is_multiple_of(4))
    });
    let text = long_mission();
    b.run(&mut FtpUpload::new(
        t,
        MISSION_PATH,
        text.clone().into_bytes(),
        Retry {
            timeout_s: 0.2,
            attempts: 10,
        },
    ))
    .unwrap();
    assert_eq!(b.files.get(MISSION_PATH), Some(text.as_bytes()));
}

#[test]
fn only_the_mission_file_can_be_written_and_uploads_are_bounded() {
    let mut b = Bench::new();
    let t = b.ground.target();
    let e = b
        .run(&mut FtpUpload::new(
            t,
            "/logs/x.mcap",
            b"x".to_vec(),
            Retry::default(),
        ))
        .unwrap_err();
    assert!(
        e.to_string().contains("only /mission.toml can be written"),
        "{e}"
    );
    let huge = vec![b'#'; 70 * 1024];
    let e = b
        .run(&mut FtpUpload::new(t, MISSION_PATH, huge, Retry::default()))
        .unwrap_err();
    assert!(e.to_string().contains("larger than 65536 bytes"), "{e}");
}

#[test]
fn download_of_a_missing_mission_says_so() {
    let mut b = Bench::new();
    let t = b.ground.target();
    let e = b
        .run(&mut FtpDownload::new(t, MISSION_PATH, Retry::default()))
        .unwrap_err();
    assert!(e.to_string().contains("FileNotFound"), "{e}");
}
