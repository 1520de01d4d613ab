//! The operator's commands: start, stop, abort.

use super::{
    Answer, App, bad_json, fail, job_error, link_error, ok, texts_json, too_fast, with_texts,
};
use crate::station::Lane;
use axum::Json;
use axum::extract::State;
use axum::extract::rejection::JsonRejection;
use axum::http::StatusCode;
use sepiida_link::mavlink::dialects::common::MavResult;
use sepiida_link::{Command, GcsError};
use serde::Deserialize;
use serde_json::json;
use std::sync::Arc;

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
