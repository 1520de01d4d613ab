//! A session with the in-process vehicle: the live feed, a parameter set and its refusal
//! with the vehicle's reason, an upload the vehicle refuses with its own parameters, an
//! upload it takes, start and abort.

use std::time::Duration;

use axum::http::StatusCode;
use futures_util::StreamExt;
use tokio_tungstenite::connect_async;
use tokio_tungstenite::tungstenite::Message;

use crate::common::*;
use crate::hostile::served;

const SINE: &str = include_str!("../../../../missions/pitch-sine-pid.toml");

async fn wait_linked(r: &axum::Router) {
    for _ in 0..100 {
        let j = json(&send(r, get("/api/state")).await.1);
        if j["state"]["link"]["ok"] == true && j["state"]["mode"] == "IDLE" {
            return;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("no heartbeat from the in-process vehicle in 10 s");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn parameters_commands_and_missions_reach_the_vehicle_and_its_refusals_come_back() {
    let v = FakeVehicle::start();
    let (_, r) = app_for(
        v.addr,
        false,
        sepiida_gcs_web::loopback_hosts(HOST.parse().unwrap()),
    )
    .await;
    wait_linked(&r).await;

    // The table: value, default, bounds, unit, description.
    let j = json(&send(&r, get("/api/params")).await.1);
    let kp = j["params"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "PIT_KP")
        .unwrap()
        .clone();
    assert_eq!(kp["value"], 0.3);
    assert_eq!(kp["default"], 0.3);
    assert_eq!(
        (kp["min"].as_f64(), kp["max"].as_f64()),
        (Some(0.0), Some(2.0))
    );
    assert!(kp["description"].as_str().unwrap().len() > 10);

    let (s, text) = send(
        &r,
        post("/api/params/set", r#"{"name":"PIT_KP","value":0.35}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{text}");
    assert_eq!(json(&text)["value"], 0.35);
    let (s, text) = send(
        &r,
        post("/api/params/set", r#"{"name":"PIT_KP","value":9}"#),
    )
    .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{text}");
    let j = json(&text);
    assert!(
        j["reason"]
            .as_str()
            .unwrap()
            .contains("`PIT_KP` = 9 is not allowed: [0, 2] m/rad"),
        "{text}"
    );
    assert_eq!(j["kept"], 0.35, "{text}");
    let (s, text) = send(
        &r,
        post("/api/params/set", r#"{"name":"NO_SUCH","value":1}"#),
    )
    .await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{text}");
    assert!(
        json(&text)["reason"].as_str().unwrap().contains("NO_SUCH"),
        "{text}"
    );

    // The vehicle's pitch limit is now 20°: the check here uses the vehicle's parameters
    // (read above) once they are refreshed, and the vehicle refuses the ±30° sine anyway.
    let (s, _) = send(
        &r,
        post("/api/params/set", r#"{"name":"PIT_LIMIT","value":20}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    let body = serde_json::json!({ "text": SINE }).to_string();
    let (s, text) = send(&r, post("/api/mission/check", body.clone())).await;
    assert_eq!(s, StatusCode::OK);
    let j = json(&text);
    assert_eq!(
        j["ok"], false,
        "checked against the vehicle's PIT_LIMIT: {text}"
    );
    assert!(
        j["problem"]["message"]
            .as_str()
            .unwrap()
            .contains("PIT_LIMIT"),
        "{text}"
    );
    let (s, _) = send(
        &r,
        post("/api/params/set", r#"{"name":"PIT_LIMIT","value":70}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);

    // Start with nothing loaded: the vehicle's reason.
    let (s, text) = send(&r, post("/api/command", r#"{"action":"start"}"#)).await;
    assert_eq!(s, StatusCode::UNPROCESSABLE_ENTITY, "{text}");
    assert!(
        json(&text)["reason"]
            .as_str()
            .unwrap()
            .contains("no mission loaded"),
        "{text}"
    );

    let (s, text) = send(&r, post("/api/mission/upload", body)).await;
    assert_eq!(s, StatusCode::OK, "{text}");
    assert!(
        json(&text)["message"].as_str().unwrap().contains("loaded"),
        "{text}"
    );
    let j = json(&send(&r, get("/api/mission/vehicle")).await.1);
    assert_eq!(j["mission"]["text"], SINE);
    assert_eq!(j["mission"]["name"], "pitch-sine-pid");
    let j = json(&send(&r, get("/api/mission/last")).await.1);
    assert_eq!(j["text"], SINE);

    let (s, text) = send(&r, post("/api/command", r#"{"action":"start"}"#)).await;
    assert_eq!(s, StatusCode::OK, "{text}");
    let j = json(&send(&r, get("/api/state")).await.1);
    assert!(j["state"]["mission_start_t_s"].as_f64().is_some(), "{j}");
    let (s, text) = send(&r, post("/api/command", r#"{"action":"abort"}"#)).await;
    assert_eq!(s, StatusCode::OK, "{text}");
    for _ in 0..50 {
        let j = json(&send(&r, get("/api/state")).await.1);
        if j["state"]["mode"] == "ABORT" || j["state"]["mode"] == "SURFACED" {
            let texts = j["texts"].as_array().unwrap();
            assert!(texts.iter().any(|t| t["abort"] == true), "{j}");
            // The mission's end is marked, after its start, so the page stops the prediction there.
            let (start, end) = (
                j["state"]["mission_start_t_s"].as_f64().unwrap(),
                j["state"]["mission_end_t_s"].as_f64(),
            );
            assert!(end.is_some_and(|e| e >= start), "{j}");
            return;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("the vehicle never showed ABORT");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_feed_carries_rows_at_the_telemetry_rate() {
    let v = FakeVehicle::start();
    let addr = served(v.addr).await;
    let (mut ws, _) = connect_async(format!("ws://{addr}/ws")).await.unwrap();
    let started = tokio::time::Instant::now();
    let (mut rows, mut depths, mut states) = (0usize, 0usize, 0usize);
    while started.elapsed() < Duration::from_secs(3) {
        let Ok(Some(Ok(Message::Text(t)))) =
            tokio::time::timeout(Duration::from_secs(2), ws.next()).await
        else {
            continue;
        };
        let m = json(t.as_str());
        match m["type"].as_str() {
            Some("rows") => {
                for r in m["rows"].as_array().unwrap() {
                    rows += 1;
                    assert!(r[2].is_f64(), "every row has the pitch: {r}");
                    if r[1].is_f64() {
                        depths += 1;
                    }
                }
            }
            Some("state") => states += 1,
            _ => {}
        }
    }
    // The first second goes to the link coming up; then 10 Hz attitude, 2 Hz depth, 2 Hz
    // state.
    assert!((15..=32).contains(&rows), "{rows} rows in 3 s");
    assert!((2..=7).contains(&depths), "{depths} depths in 3 s");
    assert!(states >= 4, "{states} states");
}
