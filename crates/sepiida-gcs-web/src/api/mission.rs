//! Missions: check, predict and upload a text; the vehicle's mission, read and watched.

use super::{
    Answer, App, bad_json, fail, hash_text, job_error, link_error, ok, too_fast, with_texts,
};
use crate::mission::{self, MAX_MISSION_BYTES};
use crate::station::{Lane, unix_ms};
use axum::Json;
use axum::extract::State;
use axum::extract::rejection::JsonRejection;
use axum::http::StatusCode;
use sepiida_fsw::params::Registry;
use sepiida_link::ftp::{FtpError, MAX_UPLOAD, MISSION_PATH};
use sepiida_link::{FtpDownload, FtpUpload, GcsError};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::sync::Arc;
use std::time::Duration;

/// The mission on the vehicle, as last read or sent.
#[derive(Debug, Clone, Serialize)]
pub struct VehicleMission {
    /// Its text; None when the vehicle has none.
    pub text: Option<String>,
    /// Its hash (hex), to tell changes.
    pub hash: String,
    /// Its name, when it parses.
    pub name: Option<String>,
    /// When it was read (Unix ms).
    pub read_unix_ms: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
/// `{"text": …}`: a mission file's text.
pub struct MissionText {
    text: String,
}

fn mission_body(body: Result<Json<MissionText>, JsonRejection>) -> Result<String, Answer> {
    let Json(m) = body.map_err(bad_json)?;
    if m.text.len() > MAX_MISSION_BYTES {
        return Err(fail(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!(
                "the mission is {} bytes; at most {MAX_MISSION_BYTES}",
                m.text.len()
            ),
        ));
    }
    Ok(m.text)
}

/// Check on a blocking thread (a dive's trim is a solver run).
async fn check_text(
    app: &Arc<App>,
    text: String,
) -> Result<(sepiida_fsw::Mission, String), mission::Problem> {
    let app2 = app.clone();
    let (params, source) = app.params();
    tokio::task::spawn_blocking(move || {
        mission::check(&text, &app2.vehicle, &params).map(|m| (m, source))
    })
    .await
    .unwrap_or_else(|e| {
        Err(mission::Problem {
            message: format!("the check failed: {e}"),
            key: None,
            line: None,
        })
    })
}

/// `POST /api/mission/check {"text"}`: the checks of `sepiida mission check`, against the
/// vehicle file and the vehicle's parameters, with the line of the error.
pub async fn check(
    State(app): State<Arc<App>>,
    body: Result<Json<MissionText>, JsonRejection>,
) -> Answer {
    let text = match mission_body(body) {
        Ok(t) => t,
        Err(a) => return a,
    };
    if !app.buckets.check.take() {
        return too_fast("check");
    }
    let (_, source) = app.params();
    match check_text(&app, text).await {
        Ok((m, source)) => {
            ok(json!({"ok": true, "summary": mission::summary(&m), "checked_against": source}))
        }
        Err(p) => Answer(
            StatusCode::OK,
            json!({"ok": false, "problem": p, "checked_against": source}),
        ),
    }
}

/// `POST /api/mission/predict {"text"}`: fly it in lockstep SITL from the vehicle's depth.
pub async fn predict(
    State(app): State<Arc<App>>,
    body: Result<Json<MissionText>, JsonRejection>,
) -> Answer {
    let text = match mission_body(body) {
        Ok(t) => t,
        Err(a) => return a,
    };
    if !app.buckets.predict.take() {
        return too_fast("prediction");
    }
    let Ok(_permit) = app.predicting.try_acquire() else {
        return fail(
            StatusCode::TOO_MANY_REQUESTS,
            "a prediction is already running; wait for it",
        );
    };
    let hash = hash_text(&text);
    let (m, source) = match check_text(&app, text).await {
        Ok(x) => x,
        Err(p) => return Answer(StatusCode::OK, json!({"ok": false, "problem": p})),
    };
    let depth = app.station.shared.lock().snapshot.depth_m;
    let (params, _) = app.params();
    let app2 = app.clone();
    let p = match tokio::task::spawn_blocking(move || {
        mission::predict(&app2.vehicle, m, params, depth)
    })
    .await
    {
        Ok(p) => Arc::new(p),
        Err(e) => {
            return fail(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!("the prediction failed: {e}"),
            );
        }
    };
    app.memory().prediction = Some((hash.clone(), p.clone()));
    ok(json!({"ok": true, "hash": hash, "prediction": *p, "checked_against": source}))
}

/// `POST /api/mission/upload {"text"}`: checked here, then by the vehicle.
pub async fn upload(
    State(app): State<Arc<App>>,
    body: Result<Json<MissionText>, JsonRejection>,
) -> Answer {
    let text = match mission_body(body) {
        Ok(t) => t,
        Err(a) => return a,
    };
    if !app.buckets.write.take() {
        return too_fast("upload");
    }
    let m = match check_text(&app, text.clone()).await {
        Ok((m, _)) => m,
        Err(p) => {
            return Answer(
                StatusCode::UNPROCESSABLE_ENTITY,
                json!({"ok": false, "problem": p, "reason": format!("not sent: {}", p.message)}),
            );
        }
    };
    if text.len() > MAX_UPLOAD {
        return fail(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("the vehicle takes at most {MAX_UPLOAD} bytes"),
        );
    }
    let st = &app.station;
    let ex = FtpUpload::new(st.target, MISSION_PATH, text.clone().into_bytes(), st.retry);
    let outcome = match st.run(Lane::Ftp, "uploading the mission", ex).await {
        Ok(o) => o,
        Err(e) => return job_error(e),
    };
    match outcome.result {
        Ok(()) => {
            let loaded = outcome
                .texts
                .iter()
                .find(|t| t.text.contains("loaded"))
                .map(|t| t.text.clone());
            let vm = VehicleMission {
                hash: hash_text(&text),
                name: Some(m.name.clone()),
                text: Some(text.clone()),
                read_unix_ms: unix_ms(),
            };
            {
                let mut mem = app.memory();
                mem.last_uploaded = Some(text);
                mem.vehicle_mission = Some(vm.clone());
            }
            st.shared
                .publish(json!({"type": "mission", "by_us": true, "mission": vm}).to_string());
            ok(
                json!({"ok": true, "message": loaded.unwrap_or_else(|| format!("uploaded to {MISSION_PATH}")), "hash": vm.hash}),
            )
        }
        Err(e) => {
            let reason = match &e {
                GcsError::Refused { reason, .. } => {
                    with_texts(reason, false, &outcome.texts, st.shared.signing)
                }
                GcsError::FtpRefused { .. } => {
                    with_texts(&e.to_string(), false, &outcome.texts, st.shared.signing)
                }
                e => e.to_string(),
            };
            Answer(link_error(&e), json!({"ok": false, "reason": reason}))
        }
    }
}

/// Read the vehicle's mission and note a change; `by_us` is false for a watcher's read.
pub async fn read_vehicle_mission(app: &Arc<App>) -> Result<VehicleMission, Answer> {
    let st = &app.station;
    let ex = FtpDownload::new(st.target, MISSION_PATH, st.retry).max_size(MAX_UPLOAD as u64);
    let outcome = st
        .run(Lane::Ftp, "reading the vehicle's mission", ex)
        .await
        .map_err(job_error)?;
    let text = match outcome.result {
        Ok(bytes) => Some(String::from_utf8_lossy(&bytes).into_owned()),
        Err(GcsError::FtpRefused {
            code: FtpError::FileNotFound,
            ..
        }) => None,
        Err(e) => return Err(fail(link_error(&e), e.to_string())),
    };
    let name = text.as_deref().and_then(|t| {
        sepiida_fsw::Mission::from_toml_str(t, &app.vehicle, Registry::default().values())
            .ok()
            .map(|m| m.name)
    });
    let vm = VehicleMission {
        hash: hash_text(text.as_deref().unwrap_or("")),
        text,
        name,
        read_unix_ms: unix_ms(),
    };
    let changed = {
        let mut m = app.memory();
        let changed = m
            .vehicle_mission
            .as_ref()
            .is_some_and(|old| old.hash != vm.hash);
        m.vehicle_mission = Some(vm.clone());
        changed
    };
    if changed {
        st.shared.publish(
            json!({"type": "mission", "by_us": false, "changed": true, "mission": vm}).to_string(),
        );
    }
    Ok(vm)
}

/// `GET /api/mission/vehicle`: the mission loaded on the vehicle.
pub async fn vehicle_mission(State(app): State<Arc<App>>) -> Answer {
    if !app.buckets.write.take() {
        return too_fast("mission");
    }
    match read_vehicle_mission(&app).await {
        Ok(vm) => ok(json!({"ok": true, "mission": vm})),
        Err(a) => a,
    }
}

/// `GET /api/mission/last`: the text last uploaded from here, and the last prediction.
pub async fn last_mission(State(app): State<Arc<App>>) -> Answer {
    let m = app.memory();
    let prediction = m
        .prediction
        .as_ref()
        .map(|(h, p)| json!({"hash": h, "prediction": **p}));
    ok(
        json!({"ok": true, "text": m.last_uploaded, "hash": m.last_uploaded.as_deref().map(hash_text), "prediction": prediction}),
    )
}

/// Re-read the vehicle's mission every `period`, and soon after the vehicle says it loaded
/// one (another station's upload): the page's "the mission changed" notice.
pub async fn watch_mission(app: Arc<App>, period: Duration) {
    let mut events = app.station.shared.events.subscribe();
    let mut next = tokio::time::Instant::now() + Duration::from_secs(1);
    loop {
        tokio::select! {
            _ = tokio::time::sleep_until(next) => {}
            e = events.recv() => {
                match e {
                    Ok(text) if text.contains("\"type\":\"text\"") && text.contains("loaded") => {
                        next = tokio::time::Instant::now() + Duration::from_millis(300);
                    }
                    Err(tokio::sync::broadcast::error::RecvError::Closed) => return,
                    _ => {}
                }
                continue;
            }
        }
        next = tokio::time::Instant::now() + period;
        // Only while the vehicle is there; a failed read is tried again next time.
        let linked = app.station.shared.lock().snapshot.link.ok;
        if linked {
            let _ = read_vehicle_mission(&app).await;
        }
    }
}
