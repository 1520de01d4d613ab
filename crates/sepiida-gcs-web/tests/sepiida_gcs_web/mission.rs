//! The editor's check endpoint: the checks of `sepiida mission check`, the line of the
//! error, the parameters it checked against; and the prediction.

use axum::http::StatusCode;

use crate::common::*;

const SINE: &str = include_str!("../../../../missions/pitch-sine-pid.toml");

fn body(text: &str) -> String {
    serde_json::json!({ "text": text }).to_string()
}

#[tokio::test]
async fn a_valid_mission_is_summarised() {
    let (_, r) = app(false).await;
    let (s, text) = send(&r, post("/api/mission/check", body(SINE))).await;
    assert_eq!(s, StatusCode::OK, "{text}");
    let j = json(&text);
    assert_eq!(j["ok"], true, "{text}");
    assert_eq!(j["summary"]["name"], "pitch-sine-pid");
    assert_eq!(j["summary"]["steps"][1]["kind"], "pitch_sine");
    assert!(
        j["checked_against"].as_str().unwrap().contains("default"),
        "{text}"
    );
}

#[tokio::test]
async fn an_invalid_mission_names_the_key_the_range_and_the_line() {
    let (_, r) = app(false).await;
    let bad = SINE.replace("amplitude_deg = 30.0", "amplitude_deg = 95.0");
    let line = bad
        .lines()
        .position(|l| l.starts_with("amplitude_deg"))
        .unwrap()
        + 1;
    let (s, text) = send(&r, post("/api/mission/check", body(&bad))).await;
    assert_eq!(s, StatusCode::OK, "{text}");
    let j = json(&text);
    assert_eq!(j["ok"], false);
    let p = &j["problem"];
    assert_eq!(p["key"], "step[1].amplitude_deg", "{text}");
    assert_eq!(p["line"], line, "{text}");
    // The same message `sepiida mission check` gives: the value and the allowed range.
    let want = sepiida_fsw::Mission::from_toml_str(
        &bad,
        &vehicle(),
        sepiida_fsw::params::Registry::default().values(),
    )
    .unwrap_err()
    .to_string();
    assert_eq!(p["message"], want.as_str());

    let typo = SINE.replace("period_s = 60.0", "period_s = = 60.0");
    let line = typo
        .lines()
        .position(|l| l.starts_with("period_s"))
        .unwrap()
        + 1;
    let j = json(&send(&r, post("/api/mission/check", body(&typo))).await.1);
    assert_eq!(j["problem"]["line"], line, "{j}");
    let j = json(
        &send(
            &r,
            post("/api/mission/check", body("[mission]\nname = \"x\"\n")),
        )
        .await
        .1,
    );
    assert_eq!(j["ok"], false, "{j}");
}

#[tokio::test]
async fn an_invalid_mission_is_not_uploaded_nor_predicted() {
    let (_, r) = app(false).await;
    let bad = SINE.replace("amplitude_deg = 30.0", "amplitude_deg = 95.0");
    let (s, text) = send(&r, post("/api/mission/upload", body(&bad))).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{text}");
    assert!(
        json(&text)["reason"]
            .as_str()
            .unwrap()
            .starts_with("not sent"),
        "{text}"
    );
    let j = json(&send(&r, post("/api/mission/predict", body(&bad))).await.1);
    assert_eq!(j["ok"], false, "{j}");
}

#[tokio::test]
async fn the_prediction_flies_the_mission_to_its_end() {
    let (_, r) = app(false).await;
    let (s, text) = send(&r, post("/api/mission/predict", body(SINE))).await;
    assert_eq!(s, StatusCode::OK, "{text}");
    let j = json(&text);
    let p = &j["prediction"];
    assert_eq!(p["completes"], true, "{}", p["end"]);
    // 20 s level, then four 60 s periods.
    let simulated = p["simulated_s"].as_f64().unwrap();
    assert!((simulated - 260.0).abs() < 1.0, "{simulated}");
    let pitch: Vec<f64> = p["pitch_deg"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let max = pitch.iter().cloned().fold(f64::MIN, f64::max);
    // The PID tracks ±30° within a few degrees (docs/flight-software.md: 1.6° RMS).
    assert!((max - 30.0).abs() < 5.0, "max pitch {max}");
    assert!(p["t_s"].as_array().unwrap().len() <= 4001);
    // No vehicle heard yet: the SITL's own start depth for a mission without a tare.
    assert_eq!(p["start_depth_m"], 3.0);
}
