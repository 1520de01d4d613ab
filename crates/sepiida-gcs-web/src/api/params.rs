//! The vehicle's parameters: the list with the registry's bounds, and sets.

use super::{Answer, App, bad_json, fail, job_error, link_error, ok, too_fast, with_texts};
use crate::station::{Lane, Outcome, unix_ms};
use axum::Json;
use axum::extract::rejection::JsonRejection;
use axum::extract::{Query, State};
use axum::http::StatusCode;
use sepiida_fsw::params::{ParamKind, Registry};
use sepiida_link::{GcsError, ParamList, ParamSet};
use sepiida_model::validate::{Invalid, quoted};
use serde::Deserialize;
use serde_json::json;
use std::sync::Arc;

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
