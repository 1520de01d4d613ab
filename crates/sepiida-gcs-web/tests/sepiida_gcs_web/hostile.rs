//! Hostile requests: malformed, oversized, unknown fields, paths, floods, and WebSocket
//! messages that are not ours. Each gets a clear refusal and none reaches the vehicle
//! (there is none here: a request that did would time out instead).

use std::time::Duration;

use axum::http::StatusCode;
use futures_util::{SinkExt, StreamExt};
use tokio_tungstenite::connect_async;
use tokio_tungstenite::tungstenite::Message;

use crate::common::*;

#[tokio::test]
async fn malformed_bodies_are_refused_with_a_reason() {
    let (_, r) = app(false).await;
    for (path, body, want) in [
        ("/api/command", "{", StatusCode::BAD_REQUEST),
        (
            "/api/command",
            r#"{"action":"selfdestruct"}"#,
            StatusCode::UNPROCESSABLE_ENTITY,
        ),
        (
            "/api/command",
            r#"{"action":"abort","extra":1}"#,
            StatusCode::UNPROCESSABLE_ENTITY,
        ),
        (
            "/api/params/set",
            r#"{"name":"PIT_KP"}"#,
            StatusCode::UNPROCESSABLE_ENTITY,
        ),
        (
            "/api/params/set",
            r#"{"name":"PIT_KP","value":"0.3"}"#,
            StatusCode::UNPROCESSABLE_ENTITY,
        ),
        (
            "/api/params/set",
            r#"{"name":"../../etc","value":1}"#,
            StatusCode::BAD_REQUEST,
        ),
        (
            "/api/params/set",
            r#"{"name":"A_NAME_LONGER_THAN_16","value":1}"#,
            StatusCode::BAD_REQUEST,
        ),
        (
            "/api/params/set",
            r#"{"name":"PIT_KP","value":1e300}"#,
            StatusCode::BAD_REQUEST,
        ),
        (
            "/api/mission/check",
            r#"{"text":5}"#,
            StatusCode::UNPROCESSABLE_ENTITY,
        ),
        (
            "/api/logs/download",
            r#"{"name":"../../secret"}"#,
            StatusCode::BAD_REQUEST,
        ),
        (
            "/api/logs/download",
            r#"{"name":".hidden"}"#,
            StatusCode::BAD_REQUEST,
        ),
    ] {
        let (s, text) = send(&r, post(path, body)).await;
        assert_eq!(s, want, "{path} {body}: {text}");
        let j = json(&text);
        assert_eq!(j["ok"], false, "{text}");
        assert!(
            j["reason"].as_str().is_some_and(|r| !r.is_empty()),
            "{text}"
        );
    }
}

#[tokio::test]
async fn oversized_bodies_are_cut_off() {
    let (_, r) = app(false).await;
    // Over the body limit: refused before it is parsed.
    let huge = format!(r#"{{"text":"{}"}}"#, "#".repeat(300 * 1024));
    let (s, _) = send(&r, post("/api/mission/check", huge)).await;
    assert_eq!(s, StatusCode::PAYLOAD_TOO_LARGE);
    // Under the body limit, over the mission limit.
    let big = format!(r#"{{"text":"{}"}}"#, "#".repeat(100 * 1024));
    let (s, text) = send(&r, post("/api/mission/check", big)).await;
    assert_eq!(s, StatusCode::PAYLOAD_TOO_LARGE, "{text}");
    assert!(text.contains("at most"), "{text}");
}

#[tokio::test]
async fn log_paths_cannot_leave_the_log_folder() {
    let (_, r) = app(false).await;
    for path in [
        "/api/logs/file/..%2F..%2Fetc%2Fpasswd",
        "/api/logs/file/.hidden",
        "/api/logs/plot/..",
        "/api/logs/plot/a%5Cb",
    ] {
        let (s, text) = send(&r, get(path)).await;
        assert_eq!(s, StatusCode::BAD_REQUEST, "{path}: {text}");
    }
    let (s, text) = send(&r, get("/api/logs/file/flight-99.mcap")).await;
    assert_eq!(s, StatusCode::NOT_FOUND, "{text}");
}

#[tokio::test]
async fn a_flood_of_checks_is_rate_limited() {
    let (_, r) = app(false).await;
    let body = r#"{"text":"[mission]"}"#;
    let mut limited = 0;
    for _ in 0..100 {
        if send(&r, post("/api/mission/check", body)).await.0 == StatusCode::TOO_MANY_REQUESTS {
            limited += 1;
        }
    }
    // 40 at once, 20 a second after that: most of a burst of 100 is turned away.
    assert!(limited >= 50, "{limited} of 100 limited");
}

/// The router on a real loopback port (WebSockets need one).
pub async fn served(vehicle: std::net::SocketAddr) -> std::net::SocketAddr {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (_, r) = app_for(vehicle, false, sepiida_gcs_web::loopback_hosts(addr)).await;
    tokio::spawn(async move {
        axum::serve(listener, r).await.unwrap();
    });
    addr
}

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// The next message that is not a row, state or text; None when the socket ends.
pub async fn next_text(ws: &mut Ws) -> Option<serde_json::Value> {
    let m = tokio::time::timeout(Duration::from_secs(5), ws.next())
        .await
        .ok()??
        .ok()?;
    match m {
        Message::Text(t) => Some(json(t.as_str())),
        Message::Close(f) => Some(serde_json::json!({"closed": f.map(|f| u16::from(f.code))})),
        _ => Some(serde_json::json!({})),
    }
}

/// Read until a close frame; its code.
async fn close_code(ws: &mut Ws) -> Option<u16> {
    for _ in 0..200 {
        match next_text(ws).await {
            None => return None,
            Some(v) if v.get("closed").is_some() => return v["closed"].as_u64().map(|c| c as u16),
            Some(_) => {}
        }
    }
    None
}

#[tokio::test]
async fn the_websocket_says_hello_answers_a_ping_and_closes_on_anything_else() {
    let addr = served(closed_port()).await;
    let url = format!("ws://{addr}/ws?history_s=60");
    let (mut ws, _) = connect_async(&url).await.unwrap();
    let hello = next_text(&mut ws).await.unwrap();
    assert_eq!(hello["type"], "hello", "{hello}");
    assert!(
        hello["rows"].is_array() && hello["state"].is_object(),
        "{hello}"
    );
    ws.send(Message::Text(r#"{"type":"ping","t":1.5}"#.into()))
        .await
        .unwrap();
    let mut pong = None;
    for _ in 0..20 {
        let m = next_text(&mut ws).await.unwrap();
        if m["type"] == "pong" {
            pong = Some(m);
            break;
        }
    }
    assert_eq!(pong.unwrap()["t"], 1.5);

    // Not ours: closed with 1008 (policy).
    ws.send(Message::Text(r#"{"type":"abort"}"#.into()))
        .await
        .unwrap();
    assert_eq!(close_code(&mut ws).await, Some(1008));

    // Binary: 1003 (unsupported data).
    let (mut ws, _) = connect_async(&url).await.unwrap();
    ws.send(Message::Binary(vec![0u8; 16].into()))
        .await
        .unwrap();
    assert_eq!(close_code(&mut ws).await, Some(1003));

    // Larger than 1 KiB: the connection ends (1009, message too big), it is not read.
    let (mut ws, _) = connect_async(&url).await.unwrap();
    let big = format!(r#"{{"type":"ping","pad":"{}"}}"#, "x".repeat(4096));
    let _ = ws.send(Message::Text(big.into())).await;
    let code = close_code(&mut ws).await;
    assert!(code.is_none() || code == Some(1009), "{code:?}");

    // A flood of pings: closed once past 20 at once.
    let (mut ws, _) = connect_async(&url).await.unwrap();
    for _ in 0..60 {
        if ws
            .send(Message::Text(r#"{"type":"ping"}"#.into()))
            .await
            .is_err()
        {
            break;
        }
    }
    assert_eq!(close_code(&mut ws).await, Some(1008));
}

#[tokio::test]
async fn a_websocket_from_another_origin_or_asking_too_much_is_refused() {
    let addr = served(closed_port()).await;
    use tokio_tungstenite::tungstenite::client::IntoClientRequest;
    let mut req = format!("ws://{addr}/ws").into_client_request().unwrap();
    req.headers_mut()
        .insert("origin", "http://evil.example".parse().unwrap());
    let e = connect_async(req).await.unwrap_err();
    assert!(e.to_string().contains("403"), "{e}");
    let e = connect_async(format!("ws://{addr}/ws?history_s=99999"))
        .await
        .unwrap_err();
    assert!(e.to_string().contains("400"), "{e}");
    let e = connect_async(format!("ws://{addr}/ws?evil=1"))
        .await
        .unwrap_err();
    assert!(e.to_string().contains("400"), "{e}");
}

#[tokio::test]
async fn invalid_request_values_are_refused_in_the_one_form() {
    let (_, r) = app(false).await;
    for (path, body, reason) in [
        (
            "/api/params/set",
            r#"{"name":"../../etc","value":1}"#,
            "POST /api/params/set: `name` = \"../../etc\" is not allowed: a parameter name, 1–16 \
             of A–Z, 0–9 and _",
        ),
        (
            "/api/params/set",
            r#"{"name":"PIT_KP","value":1e300}"#,
            "POST /api/params/set: `value` = 1e300 is not allowed: a finite \
             number within ±3.4e38 (a parameter travels as a 32-bit float)",
        ),
        (
            "/api/logs/download",
            r#"{"name":"../../secret"}"#,
            "POST /api/logs/download: `name` = \"../../secret\" is not allowed: a log name as the \
             list shows them (e.g. flight-1.mcap)",
        ),
    ] {
        let (s, text) = send(&r, post(path, body)).await;
        assert_eq!(s, StatusCode::BAD_REQUEST, "{path} {body}: {text}");
        assert_eq!(json(&text)["reason"], reason, "{text}");
    }
    let (s, text) = send(&r, get("/api/logs/plot/..")).await;
    assert_eq!(s, StatusCode::BAD_REQUEST, "{text}");
    assert_eq!(
        json(&text)["reason"],
        "GET /api/logs/…/{name}: `name` = \"..\" is not allowed: a log name as the list shows \
         them (e.g. flight-1.mcap)"
    );
}
