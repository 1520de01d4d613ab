//! The HTTP and WebSocket handlers: what the page can ask, each request checked and bounded
//! before it reaches the link.
//!
//! One file per resource: `state`, `params`, `commands`, `mission`, `logs`, the WebSocket
//! (`ws`), the guard every request passes (`gate`) and the page's own files (`assets`).
//! This one holds what they share: the handlers' state and the shape of an answer.

mod assets;
mod commands;
mod gate;
mod logs;
mod mission;
mod params;
mod state;
mod ws;

pub use assets::{app_js, index, style_css, uplot_css, uplot_js, uplot_license};
pub use commands::{Action, CommandRequest, command};
pub use gate::guard;
pub use logs::{
    DownloadState, DownloadStatus, LogName, download_log, list_logs, log_file, log_plot,
};
pub use mission::{
    MissionText, VehicleMission, check, last_mission, predict, read_vehicle_mission, upload,
    vehicle_mission, watch_mission,
};
pub use params::{ParamsQuery, SetParam, params, set_param, valid_param_name};
pub use state::state;
pub use ws::{WsQuery, hello, ws};

use crate::guard::{Access, Bucket};
use crate::logs::LogStore;
use crate::mission::Prediction;
use crate::station::{JobError, Station, is_error};
use axum::Json;
use axum::extract::rejection::JsonRejection;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use sepiida_fsw::params::Registry;
use sepiida_link::{GcsError, ParamEntry, StatusText};
use sepiida_model::Vehicle;
use serde_json::json;
use std::collections::BTreeMap;
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex, MutexGuard};
use tokio::sync::Semaphore;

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
