//! The HTTP and WebSocket handlers: what the page can ask, each request checked and bounded
//! before it reaches the link.

use std::collections::BTreeMap;
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use axum::Json;
use axum::extract::rejection::JsonRejection;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, Query, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use sepiida_fsw::params::{ParamKind, Registry};
use sepiida_link::ftp::{FtpError, LOG_DIR, MAX_DATA, MAX_UPLOAD, MISSION_PATH};
use sepiida_link::mavlink::dialects::common::MavResult;
use sepiida_link::{
    Command, FtpDownload, FtpList, FtpUpload, GcsError, ParamEntry, ParamList, ParamSet, StatusText,
};
use sepiida_model::Vehicle;
use sepiida_model::validate::{Invalid, quoted, within};
use serde::{Deserialize, Serialize};
use serde_json::json;
use tokio::sync::Semaphore;

use crate::guard::{Access, Bucket, COOKIE};
use crate::logs::{self, LogStore, MAX_LOG_BYTES};
use crate::mission::{self, MAX_MISSION_BYTES, Prediction};
use crate::station::{JobError, Lane, Outcome, Station, TextItem, is_error, unix_ms};

/// Largest request body (a mission is at most 64 KiB; JSON escaping can double it).
pub const MAX_BODY_BYTES: usize = 256 * 1024;
/// Largest message a browser may send on the WebSocket.
pub const MAX_WS_MESSAGE: usize = 1024;
/// Browsers connected at once.
pub const MAX_WS_CLIENTS: usize = 16;
/// History a browser may ask for when it connects (s).
pub const MAX_HISTORY_S: f64 = 1800.0;

/// The rate limits, one bucket per kind of request.
#[derive(Debug)]
pub struct Buckets {
    /// Parameter sets, start, stop, uploads, downloads, listings.
    pub write: Bucket,
    /// The editor's check as you type.
    pub check: Bucket,
    /// Predictions.
    pub predict: Bucket,
    /// Aborts: their own bucket, generous, never emptied by anything else.
    pub abort: Bucket,
    /// WebSocket connections.
    pub connect: Bucket,
}

impl Default for Buckets {
    fn default() -> Self {
        Self {
            write: Bucket::new(10.0, 30.0),
            check: Bucket::new(20.0, 40.0),
            predict: Bucket::new(1.0, 3.0),
            abort: Bucket::new(5.0, 10.0),
            connect: Bucket::new(2.0, 10.0),
        }
    }
}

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

/// A log download's progress.
#[derive(Debug, Clone, Serialize)]
pub struct DownloadState {
    /// Bytes held.
    pub got: u64,
    /// Size the vehicle announced.
    pub size: Option<u64>,
    /// `running`, `done`, or `failed: …`.
    pub state: String,
    /// Where the download started (resumed from), bytes.
    pub resumed_at: u64,
}

/// What the handlers remember between requests.
#[derive(Debug, Default)]
pub struct Memory {
    /// The vehicle's parameter list, as last read (and updated by our sets).
    pub params: Option<Vec<ParamEntry>>,
    /// When it was read (Unix ms).
    pub params_read_unix_ms: f64,
    /// The text last uploaded from here.
    pub last_uploaded: Option<String>,
    /// The last prediction and the hash of the text it was made for.
    pub prediction: Option<(String, Arc<Prediction>)>,
    /// The vehicle's mission.
    pub vehicle_mission: Option<VehicleMission>,
    /// Log downloads by name.
    pub downloads: BTreeMap<String, DownloadState>,
}

/// Everything the handlers share.
#[derive(Debug)]
pub struct App {
    /// The link.
    pub station: Station,
    /// Who may come in.
    pub access: Access,
    /// The vehicle file missions are checked and predicted against.
    pub vehicle: Vehicle,
    /// Where it came from.
    pub vehicle_origin: String,
    /// The shore's log folder.
    pub logs: LogStore,
    /// Rates.
    pub buckets: Buckets,
    /// One prediction at a time.
    pub predicting: Semaphore,
    /// WebSocket slots.
    pub ws_slots: Arc<Semaphore>,
    memory: Mutex<Memory>,
}

impl App {
    /// The handlers' state.
    pub fn new(
        station: Station,
        access: Access,
        vehicle: Vehicle,
        vehicle_origin: String,
        logs: LogStore,
    ) -> Self {
        Self {
            station,
            access,
            vehicle,
            vehicle_origin,
            logs,
            buckets: Buckets::default(),
            predicting: Semaphore::new(1),
            ws_slots: Arc::new(Semaphore::new(MAX_WS_CLIENTS)),
            memory: Mutex::new(Memory::default()),
        }
    }

    /// What the handlers remember, for a moment.
    pub fn memory(&self) -> MutexGuard<'_, Memory> {
        self.memory.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The parameters missions are checked against: the vehicle's, once read; else the
    /// defaults. Also says which.
    pub fn params(&self) -> (Registry, String) {
        let m = self.memory();
        match &m.params {
            None => (
                Registry::default(),
                "the default parameters (the vehicle's have not been read yet)".into(),
            ),
            Some(list) => {
                let mut r = Registry::default();
                for p in list {
                    // One we do not know, or that our bounds refuse, keeps our default:
                    // the vehicle checks again on upload and has the last word.
                    let _ = r.set(&p.name, p.value);
                }
                (r, "the vehicle's parameters".into())
            }
        }
    }
}

/// An answer with a status and a JSON body.
pub struct Answer(pub StatusCode, pub serde_json::Value);

impl IntoResponse for Answer {
    fn into_response(self) -> Response {
        let mut r = (self.0, Json(self.1)).into_response();
        r.headers_mut()
            .insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
        r
    }
}

fn ok(v: serde_json::Value) -> Answer {
    Answer(StatusCode::OK, v)
}

fn fail(status: StatusCode, reason: impl Into<String>) -> Answer {
    Answer(status, json!({"ok": false, "reason": reason.into()}))
}

fn too_fast(what: &str) -> Answer {
    fail(
        StatusCode::TOO_MANY_REQUESTS,
        format!("too many {what} requests; wait a moment"),
    )
}

fn bad_json(e: JsonRejection) -> Answer {
    fail(e.status(), format!("bad request: {}", e.body_text()))
}

fn job_error(e: JobError) -> Answer {
    fail(StatusCode::SERVICE_UNAVAILABLE, e.to_string())
}

/// The status an exchange's failure maps to: refused 422, no answer 504, else 502.
fn link_error(e: &GcsError) -> StatusCode {
    match e {
        GcsError::Refused { .. }
        | GcsError::ParamRefused { .. }
        | GcsError::CommandRefused { .. }
        | GcsError::FtpRefused { .. } => StatusCode::UNPROCESSABLE_ENTITY,
        GcsError::NoAnswer { .. } => StatusCode::GATEWAY_TIMEOUT,
        GcsError::Protocol(_) => StatusCode::BAD_GATEWAY,
    }
}

/// The vehicle's reason, with the error texts that came with it when the reason does not
/// already say them, and a hint about the key when the refusal said nothing (`unexplained`:
/// a DENIED ACK or a kept parameter without a reason, and no error text) and we do not sign.
fn with_texts(reason: &str, unexplained: bool, texts: &[StatusText], signing: bool) -> String {
    let extra: Vec<&str> = texts
        .iter()
        .filter(|t| is_error(t) && !reason.contains(&t.text))
        .map(|t| t.text.as_str())
        .collect();
    let mut why = reason.to_string();
    if !signing && unexplained && extra.is_empty() {
        why.push_str(
            " (if the vehicle was started with --key, start sepiida gcs serve with the same --key)",
        );
    }
    if !extra.is_empty() {
        why = format!("{why} ({})", extra.join("; "));
    }
    why
}

fn texts_json(texts: &[StatusText]) -> Vec<String> {
    texts.iter().map(|t| t.text.clone()).collect()
}

/// Hex hash of a text (change detection, not security).
pub fn hash_text(text: &str) -> String {
    let mut h = DefaultHasher::new();
    text.hash(&mut h);
    format!("{:016x}", h.finish())
}

// ---------------------------------------------------------------- state and parameters

/// `GET /api/state`: the top bar, the station, the missions known.
pub async fn state(State(app): State<Arc<App>>) -> Answer {
    let (snapshot, texts) = {
        let s = app.station.shared.lock();
        let texts: Vec<TextItem> = s.texts.iter().rev().take(100).rev().cloned().collect();
        (s.snapshot.clone(), texts)
    };
    let (_, params_source) = app.params();
    let m = app.memory();
    ok(json!({
        "ok": true,
        "state": snapshot,
        "texts": texts,
        "vehicle": app.station.shared.vehicle.to_string(),
        "signing": app.station.shared.signing,
        "vehicle_file": app.vehicle_origin,
        "params_source": params_source,
        "last_uploaded": m.last_uploaded,
        "vehicle_mission": m.vehicle_mission,
        "version": env!("CARGO_PKG_VERSION"),
    }))
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
/// `?refresh=1`: read the list from the vehicle again.
pub struct ParamsQuery {
    refresh: Option<u8>,
}

/// `GET /api/params[?refresh=1]`: the vehicle's parameters with default, bounds, unit and
/// description from the registry this station was built with.
pub async fn params(
    State(app): State<Arc<App>>,
    q: Result<Query<ParamsQuery>, axum::extract::rejection::QueryRejection>,
) -> Answer {
    let refresh = match q {
        Ok(Query(q)) => q.refresh == Some(1),
        Err(e) => return fail(StatusCode::BAD_REQUEST, e.body_text()),
    };
    let cached = app.memory().params.clone();
    let list = match cached {
        Some(list) if !refresh => list,
        _ => {
            if !app.buckets.write.take() {
                return too_fast("parameter");
            }
            let st = &app.station;
            let ex = ParamList::new(st.target, st.retry);
            match st.run(Lane::Param, "reading the parameter list", ex).await {
                Err(e) => return job_error(e),
                Ok(Outcome { result: Err(e), .. }) => {
                    return fail(link_error(&e), e.to_string());
                }
                Ok(Outcome {
                    result: Ok(list), ..
                }) => {
                    let mut m = app.memory();
                    m.params = Some(list.clone());
                    m.params_read_unix_ms = unix_ms();
                    list
                }
            }
        }
    };
    let rows: Vec<serde_json::Value> = list
        .iter()
        .map(|p| match Registry::spec(&p.name) {
            Some(s) => json!({
                "name": p.name, "value": p.value, "default": s.default, "min": s.min,
                "max": s.max, "unit": s.unit, "description": s.description,
                "kind": match s.kind { ParamKind::Real => "real", ParamKind::Integer => "integer", ParamKind::Flag => "flag" },
                "changed": p.value != s.default,
            }),
            None => json!({"name": p.name, "value": p.value, "known": false,
                "description": "not known to this ground station (a newer vehicle?)"}),
        })
        .collect();
    let read = app.memory().params_read_unix_ms;
    ok(json!({"ok": true, "params": rows, "read_unix_ms": read}))
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
/// A parameter set: the name and the value asked for.
pub struct SetParam {
    name: String,
    value: f64,
}

/// A parameter name as MAVLink carries it: 1–16 of A–Z, 0–9, `_`.
pub fn valid_param_name(n: &str) -> bool {
    (1..=16).contains(&n.len())
        && n.chars()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
}

/// `POST /api/params/set {"name", "value"}`: the vehicle decides; its refusal comes back
/// with its reason and the value it kept.
pub async fn set_param(
    State(app): State<Arc<App>>,
    body: Result<Json<SetParam>, JsonRejection>,
) -> Answer {
    let Json(req) = match body {
        Ok(b) => b,
        Err(e) => return bad_json(e),
    };
    const SET: &str = "POST /api/params/set";
    if !valid_param_name(&req.name) {
        let name: String = req.name.chars().take(40).collect();
        return fail(
            StatusCode::BAD_REQUEST,
            Invalid::new(
                "name",
                quoted(&name),
                "a parameter name, 1–16 of A–Z, 0–9 and _",
            )
            .at(SET)
            .to_string(),
        );
    }
    // MAVLink carries a 32-bit float: a value that does not fit would arrive as infinity.
    if !(req.value.is_finite() && req.value.abs() <= f32::MAX as f64) {
        return fail(
            StatusCode::BAD_REQUEST,
            // 1e300 as written, not its 301 digits.
            Invalid::new(
                "value",
                format!("{:e}", req.value),
                "a finite number within ±3.4e38",
            )
            .because("a parameter travels as a 32-bit float")
            .at(SET)
            .to_string(),
        );
    }
    if !app.buckets.write.take() {
        return too_fast("parameter");
    }
    let st = &app.station;
    let ex = ParamSet::new(st.target, &req.name, req.value, st.retry);
    let what = format!("setting {}", req.name);
    let outcome = match st.run(Lane::Param, &what, ex).await {
        Ok(o) => o,
        Err(e) => return job_error(e),
    };
    let signing = st.shared.signing;
    match outcome.result {
        Ok(v) => {
            let mut m = app.memory();
            if let Some(list) = m.params.as_mut()
                && let Some(p) = list.iter_mut().find(|p| p.name == req.name)
            {
                p.value = v;
            }
            drop(m);
            st.shared
                .publish(json!({"type": "param", "name": req.name, "value": v}).to_string());
            ok(json!({"ok": true, "name": req.name, "value": v}))
        }
        Err(GcsError::ParamRefused {
            current, reason, ..
        }) => Answer(
            StatusCode::UNPROCESSABLE_ENTITY,
            json!({"ok": false, "name": req.name, "kept": current,
                "reason": with_texts(reason.as_deref().unwrap_or("refused without a reason"), reason.is_none(), &outcome.texts, signing)}),
        ),
        Err(e) => fail(link_error(&e), e.to_string()),
    }
}

// ---------------------------------------------------------------- commands

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
/// What the operator asks the vehicle to do.
pub enum Action {
    /// Start the loaded mission.
    Start,
    /// Stop it and hold the actuators.
    Stop,
    /// Abort: recover to the surface.
    Abort,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
/// `{"action": …}`.
pub struct CommandRequest {
    action: Action,
}

/// `POST /api/command {"action": "start" | "stop" | "abort"}`.
pub async fn command(
    State(app): State<Arc<App>>,
    body: Result<Json<CommandRequest>, JsonRejection>,
) -> Answer {
    let Json(req) = match body {
        Ok(b) => b,
        Err(e) => return bad_json(e),
    };
    let st = &app.station;
    let (lane, ex, what, done) = match req.action {
        Action::Abort => {
            if !app.buckets.abort.take() {
                return too_fast("abort");
            }
            (
                Lane::Abort,
                Command::abort(st.target, st.retry),
                "abort",
                "abort accepted: the vehicle is recovering to the surface",
            )
        }
        a => {
            if !app.buckets.write.take() {
                return too_fast("command");
            }
            match a {
                Action::Start => (
                    Lane::Command,
                    Command::start_mission(st.target, st.retry),
                    "mission start",
                    "mission started",
                ),
                _ => (
                    Lane::Command,
                    Command::stop_mission(st.target, st.retry),
                    "mission stop",
                    "mission stopped: the vehicle holds its actuators",
                ),
            }
        }
    };
    let outcome = match st.run(lane, what, ex).await {
        Ok(o) => o,
        Err(e) => return job_error(e),
    };
    match outcome.result {
        Ok(()) => {
            if matches!(req.action, Action::Start) {
                // The ACK is the start, to within a round trip: the prediction's time zero.
                let vt = st.shared.vehicle_now_s();
                let mut s = st.shared.lock();
                s.snapshot.mission_start_t_s = vt;
                s.snapshot.mission_end_t_s = None;
            }
            ok(json!({"ok": true, "message": done, "texts": texts_json(&outcome.texts)}))
        }
        Err(GcsError::Refused { what: w, reason }) => Answer(
            StatusCode::UNPROCESSABLE_ENTITY,
            json!({"ok": false, "reason": with_texts(&format!("{w} refused: {reason}"), false, &outcome.texts, st.shared.signing)}),
        ),
        // The vehicle's reason when it gave one, else the ACK's result.
        Err(GcsError::CommandRefused {
            what: w,
            result,
            reason,
        }) => {
            // A DENIED ACK that says nothing is most often a vehicle that wants signed commands.
            let unexplained = result == MavResult::MAV_RESULT_DENIED && reason.is_none();
            let why = format!(
                "{w} refused: {}",
                reason.unwrap_or_else(|| format!("{result:?}"))
            );
            Answer(
                StatusCode::UNPROCESSABLE_ENTITY,
                json!({"ok": false, "reason": with_texts(&why, unexplained, &outcome.texts, st.shared.signing)}),
            )
        }
        Err(e) => fail(link_error(&e), format!("{what}: {e}")),
    }
}

// ---------------------------------------------------------------- missions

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

// ---------------------------------------------------------------- logs

/// `GET /api/logs`: the vehicle's logs, with what the shore holds of each.
pub async fn list_logs(State(app): State<Arc<App>>) -> Answer {
    if !app.buckets.write.take() {
        return too_fast("log");
    }
    let st = &app.station;
    let ex = FtpList::new(st.target, LOG_DIR, st.retry);
    let outcome = match st.run(Lane::Ftp, "listing the logs", ex).await {
        Ok(o) => o,
        Err(e) => return job_error(e),
    };
    let mut entries = match outcome.result {
        Ok(e) => e,
        Err(e) => return fail(link_error(&e), e.to_string()),
    };
    entries.retain(|e| !e.is_dir && logs::valid_name(&e.name));
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    let m = app.memory();
    let rows: Vec<serde_json::Value> = entries
        .iter()
        .map(|e| {
            json!({"name": e.name, "size": e.size, "held": app.logs.held(&e.name),
            "download": m.downloads.get(&e.name)})
        })
        .collect();
    ok(json!({"ok": true, "logs": rows, "folder": app.logs.dir().display().to_string()}))
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
/// `{"name": …}`: a log's name.
pub struct LogName {
    name: String,
}

/// `POST /api/logs/download {"name"}`: download to the shore's log folder in the
/// background, resuming from what is there; progress comes on the WebSocket.
pub async fn download_log(
    State(app): State<Arc<App>>,
    body: Result<Json<LogName>, JsonRejection>,
) -> Answer {
    let Json(LogName { name }) = match body {
        Ok(b) => b,
        Err(e) => return bad_json(e),
    };
    if !logs::valid_name(&name) {
        return fail(
            StatusCode::BAD_REQUEST,
            not_a_log_name("POST /api/logs/download", &name),
        );
    }
    if !app.buckets.write.take() {
        return too_fast("download");
    }
    {
        let mut m = app.memory();
        if m.downloads.get(&name).is_some_and(|d| d.state == "running") {
            return fail(
                StatusCode::CONFLICT,
                format!("{name} is already downloading"),
            );
        }
        if m.downloads
            .values()
            .filter(|d| d.state == "running")
            .count()
            >= 2
        {
            return fail(
                StatusCode::TOO_MANY_REQUESTS,
                "two downloads are running already",
            );
        }
        m.downloads.insert(
            name.clone(),
            DownloadState {
                got: 0,
                size: None,
                state: "running".into(),
                resumed_at: 0,
            },
        );
    }
    tokio::spawn(run_download(app.clone(), name.clone()));
    Answer(StatusCode::ACCEPTED, json!({"ok": true, "name": name}))
}

fn progress(app: &App, name: &str, f: impl FnOnce(&mut DownloadState)) {
    let state = {
        let mut m = app.memory();
        let Some(d) = m.downloads.get_mut(name) else {
            return;
        };
        f(d);
        d.clone()
    };
    app.station
        .shared
        .publish(json!({"type": "log", "name": name, "download": state}).to_string());
}

async fn run_download(app: Arc<App>, name: String) {
    let path = app.logs.path(&name);
    let result = download_to(&app, &name, &path).await;
    progress(&app, &name, |d| match result {
        Ok(n) => {
            d.got = n;
            d.state = "done".into();
        }
        Err(e) => d.state = format!("failed: {e}"),
    });
}

/// The download itself: resume from the bytes held, checking that they are the start of
/// the log (the last chunk held is asked for again and compared), write it out.
async fn download_to(app: &Arc<App>, name: &str, path: &std::path::Path) -> Result<u64, String> {
    std::fs::create_dir_all(app.logs.dir())
        .map_err(|e| format!("cannot create {}: {e}", app.logs.dir().display()))?;
    let have = match std::fs::read(path) {
        Ok(b) if (b.len() as u64) <= MAX_LOG_BYTES => b,
        Ok(_) => Vec::new(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
    };
    let remote = format!("{LOG_DIR}/{name}");
    let held = have.len();
    let overlap = held.min(MAX_DATA);
    let mut start = held - overlap;
    let st = &app.station;
    let mut attempt = 0;
    let bytes = loop {
        attempt += 1;
        let ex = FtpDownload::resume(st.target, &remote, have[..start].to_vec(), st.retry)
            .max_size(MAX_LOG_BYTES);
        progress(app, name, |d| d.resumed_at = start as u64);
        let app2 = app.clone();
        let name2 = name.to_string();
        let mut last_publish = 0.0;
        let on_step: crate::station::OnStep<FtpDownload> = Box::new(move |ex: &FtpDownload| {
            let now = app2.station.shared.now();
            if now - last_publish >= 0.25 {
                last_publish = now;
                let (got, size) = (ex.received().len() as u64, ex.size());
                progress(&app2, &name2, |d| {
                    d.got = got;
                    d.size = size;
                });
            }
        });
        let what = format!("download of {remote}");
        let outcome = st
            .run_with(Lane::Ftp, &what, ex, Some(on_step))
            .await
            .map_err(|e| e.to_string())?;
        match outcome.result {
            Ok(bytes) => {
                let resumed = start > 0 && bytes.len() >= held;
                if resumed && bytes[start..held] != have[start..] && attempt == 1 {
                    // What we held is not the start of this log: download it whole.
                    start = 0;
                    continue;
                }
                break bytes;
            }
            Err(e) => {
                // Keep what came, so that the next try resumes there.
                let got = outcome.exchange.received();
                let kept = if got.len() > held && std::fs::write(path, got).is_ok() {
                    format!("; {} bytes kept: download again to resume", got.len())
                } else {
                    String::new()
                };
                return Err(format!("{e}{kept}"));
            }
        }
    };
    let tmp = path.with_extension("part");
    std::fs::write(&tmp, &bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(bytes.len() as u64)
}

/// A log name the request gave that the list would never show, in the one form.
fn not_a_log_name(request: &str, name: &str) -> String {
    let name: String = name.chars().take(80).collect();
    Invalid::new("name", quoted(&name), "a log name as the list shows them")
        .because("e.g. flight-1.mcap")
        .at(request)
        .to_string()
}

fn local_log(app: &App, name: &str) -> Result<std::path::PathBuf, Answer> {
    if !logs::valid_name(name) {
        return Err(fail(
            StatusCode::BAD_REQUEST,
            not_a_log_name("GET /api/logs/…/{name}", name),
        ));
    }
    let path = app.logs.path(name);
    if !path.is_file() {
        return Err(fail(
            StatusCode::NOT_FOUND,
            format!("{name} has not been downloaded to the shore yet"),
        ));
    }
    Ok(path)
}

/// `GET /api/logs/file/{name}`: the downloaded log, to save in the browser.
pub async fn log_file(State(app): State<Arc<App>>, Path(name): Path<String>) -> Response {
    let path = match local_log(&app, &name) {
        Ok(p) => p,
        Err(a) => return a.into_response(),
    };
    match tokio::fs::read(&path).await {
        Ok(bytes) => (
            [
                (header::CONTENT_TYPE, "application/octet-stream".to_string()),
                (
                    header::CONTENT_DISPOSITION,
                    format!("attachment; filename=\"{name}\""),
                ),
            ],
            bytes,
        )
            .into_response(),
        Err(e) => fail(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("cannot read {}: {e}", path.display()),
        )
        .into_response(),
    }
}

/// `GET /api/logs/plot/{name}`: the viewer's series of a downloaded log.
pub async fn log_plot(State(app): State<Arc<App>>, Path(name): Path<String>) -> Answer {
    let path = match local_log(&app, &name) {
        Ok(p) => p,
        Err(a) => return a,
    };
    if !app.buckets.check.take() {
        return too_fast("plot");
    }
    match tokio::task::spawn_blocking(move || logs::plot(&path, &name)).await {
        Ok(Ok(p)) => ok(json!({"ok": true, "plot": p})),
        Ok(Err(e)) => fail(StatusCode::UNPROCESSABLE_ENTITY, e.to_string()),
        Err(e) => fail(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()),
    }
}

// ---------------------------------------------------------------- the WebSocket

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
/// `?history_s=N`: seconds of rows in the hello.
pub struct WsQuery {
    history_s: Option<f64>,
}

/// `GET /ws[?history_s=N]`: the live feed. The browser gets a `hello` with the last N
/// seconds of rows (at most 30 min), the texts and the state, then every row, text, state,
/// mission and log message as it happens. What the browser may send: `{"type":"ping"}`,
/// at most 1 KiB, at most 10 a second; anything else closes the connection.
pub async fn ws(
    State(app): State<Arc<App>>,
    q: Result<Query<WsQuery>, axum::extract::rejection::QueryRejection>,
    upgrade: WebSocketUpgrade,
) -> Response {
    let history_s = match q {
        Ok(Query(q)) => q.history_s.unwrap_or(300.0),
        Err(e) => return fail(StatusCode::BAD_REQUEST, e.body_text()).into_response(),
    };
    if let Err(e) = within("history_s", history_s, 0.0, MAX_HISTORY_S, "s") {
        return fail(StatusCode::BAD_REQUEST, e.at("GET /ws").to_string()).into_response();
    }
    if !app.buckets.connect.take() {
        return too_fast("connection").into_response();
    }
    let Ok(slot) = app.ws_slots.clone().try_acquire_owned() else {
        return fail(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("{MAX_WS_CLIENTS} browsers are connected already"),
        )
        .into_response();
    };
    upgrade
        .max_message_size(MAX_WS_MESSAGE)
        .max_frame_size(MAX_WS_MESSAGE)
        .on_upgrade(move |socket| async move {
            client(socket, app, history_s).await;
            drop(slot);
        })
}

/// The `hello`: recent rows, texts, state.
pub fn hello(app: &App, history_s: f64) -> String {
    let (rows, texts, state) = {
        let s = app.station.shared.lock();
        let last = s.history.back().map_or(0.0, |r| r.t_s);
        let from = s.history.partition_point(|r| r.t_s < last - history_s);
        let rows: Vec<_> = s.history.range(from..).copied().collect();
        let texts: Vec<TextItem> = s.texts.iter().rev().take(100).rev().cloned().collect();
        (rows, texts, s.snapshot.clone())
    };
    json!({"type": "hello", "rows": rows, "texts": texts, "state": state,
        "vehicle": app.station.shared.vehicle.to_string(), "signing": app.station.shared.signing})
    .to_string()
}

async fn close(socket: &mut WebSocket, code: u16, why: &str) {
    let _ = socket
        .send(Message::Close(Some(CloseFrame {
            code,
            reason: why.to_string().into(),
        })))
        .await;
}

async fn client(mut socket: WebSocket, app: Arc<App>, history_s: f64) {
    use tokio::sync::broadcast::error::RecvError;
    let mut events = app.station.shared.events.subscribe();
    if socket
        .send(Message::Text(hello(&app, history_s).into()))
        .await
        .is_err()
    {
        return;
    }
    let rate = Bucket::new(10.0, 20.0);
    loop {
        tokio::select! {
            e = events.recv() => match e {
                Ok(text) => {
                    if socket.send(Message::Text(text.as_ref().into())).await.is_err() {
                        return;
                    }
                }
                // A browser too slow for the feed starts again from a fresh hello.
                Err(RecvError::Lagged(_)) => {
                    if socket.send(Message::Text(hello(&app, history_s).into())).await.is_err() {
                        return;
                    }
                }
                Err(RecvError::Closed) => return,
            },
            m = socket.recv() => match m {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => return,
                Some(Ok(Message::Ping(_) | Message::Pong(_))) => {}
                Some(Ok(Message::Binary(_))) => {
                    return close(&mut socket, 1003, "binary messages are not accepted").await;
                }
                Some(Ok(Message::Text(t))) => {
                    if !rate.take() {
                        return close(&mut socket, 1008, "too many messages").await;
                    }
                    match serde_json::from_str::<serde_json::Value>(t.as_str()) {
                        Ok(v) if v.get("type").and_then(|t| t.as_str()) == Some("ping") => {
                            let pong = json!({"type": "pong", "t": v.get("t").and_then(|t| t.as_f64()), "unix_ms": unix_ms()});
                            if socket.send(Message::Text(pong.to_string().into())).await.is_err() {
                                return;
                            }
                        }
                        _ => return close(&mut socket, 1008, "unknown message; only {\"type\":\"ping\"} is accepted").await,
                    }
                }
            },
        }
    }
}

// ---------------------------------------------------------------- the guard and the assets

/// Every request: the login, the guard, the security headers.
pub async fn guard(State(app): State<Arc<App>>, req: Request, next: Next) -> Response {
    // The login: `/?token=…` once, then the cookie.
    if req.uri().path() == "/"
        && let Some(q) = req.uri().query()
        && let Some(t) = q.split('&').find_map(|kv| kv.strip_prefix("token="))
    {
        if app.access.token_matches(t) {
            let cookie = format!("{COOKIE}={t}; HttpOnly; SameSite=Strict; Path=/");
            return (
                StatusCode::SEE_OTHER,
                [
                    (header::LOCATION, "/".to_string()),
                    (header::SET_COOKIE, cookie),
                ],
            )
                .into_response();
        }
        return (
            StatusCode::UNAUTHORIZED,
            "wrong token: use the one sepiida gcs serve printed",
        )
            .into_response();
    }
    if let Err(r) = app.access.check(req.method(), req.headers()) {
        let (status, text) = r.answer();
        return (status, text).into_response();
    }
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    for (k, v) in [
        (
            header::CONTENT_SECURITY_POLICY,
            "default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'; connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'self'",
        ),
        (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        (header::X_FRAME_OPTIONS, "DENY"),
        (header::REFERRER_POLICY, "no-referrer"),
    ] {
        h.insert(k, HeaderValue::from_static(v));
    }
    res
}

/// One embedded file.
fn asset(content_type: &'static str, body: &'static [u8]) -> Response {
    (
        [
            (header::CONTENT_TYPE, content_type),
            (header::CACHE_CONTROL, "no-cache"),
        ],
        body,
    )
        .into_response()
}

/// `GET /`.
pub async fn index() -> Response {
    asset(
        "text/html; charset=utf-8",
        include_bytes!("../assets/index.html"),
    )
}

/// `GET /app.js`.
pub async fn app_js() -> Response {
    asset(
        "text/javascript; charset=utf-8",
        include_bytes!("../assets/app.js"),
    )
}

/// `GET /style.css`.
pub async fn style_css() -> Response {
    asset(
        "text/css; charset=utf-8",
        include_bytes!("../assets/style.css"),
    )
}

/// `GET /vendor/uplot.js` (uPlot 1.6.32, MIT).
pub async fn uplot_js() -> Response {
    asset(
        "text/javascript; charset=utf-8",
        include_bytes!("../assets/vendor/uplot-1.6.32/uPlot.iife.min.js"),
    )
}

/// `GET /vendor/uplot.css`.
pub async fn uplot_css() -> Response {
    asset(
        "text/css; charset=utf-8",
        include_bytes!("../assets/vendor/uplot-1.6.32/uPlot.min.css"),
    )
}

/// `GET /vendor/uplot-LICENSE.txt`.
pub async fn uplot_license() -> Response {
    asset(
        "text/plain; charset=utf-8",
        include_bytes!("../assets/vendor/uplot-1.6.32/LICENSE"),
    )
}
