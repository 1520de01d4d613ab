//! `GET /api/state`: the top bar, the station, the missions known.

use super::{Answer, App, ok};
use crate::station::TextItem;
use axum::extract::State;
use serde_json::json;
use std::sync::Arc;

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
