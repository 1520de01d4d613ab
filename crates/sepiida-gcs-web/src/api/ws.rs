//! The WebSocket: the live feed to the browser.

use super::{App, MAX_HISTORY_S, MAX_WS_CLIENTS, MAX_WS_MESSAGE, fail, too_fast};
use crate::guard::Bucket;
use crate::station::{TextItem, unix_ms};
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use sepiida_model::validate::within;
use serde::Deserialize;
use serde_json::json;
use std::sync::Arc;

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
