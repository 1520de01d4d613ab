//! Who gets in: the Host check on loopback, the origin check on changes, the login token
//! beyond loopback, and the headers every answer carries.

use axum::body::Body;
use axum::http::{Request, StatusCode};

use crate::common::*;

#[tokio::test]
async fn loopback_serves_the_page_and_refuses_a_foreign_host() {
    let (_, r) = app(false).await;
    let (s, page) = send(&r, get("/")).await;
    assert_eq!(s, StatusCode::OK);
    assert!(page.contains("ABORT"), "{page}");
    for path in [
        "/app.js",
        "/style.css",
        "/vendor/uplot.js",
        "/vendor/uplot.css",
        "/vendor/uplot-LICENSE.txt",
    ] {
        assert_eq!(send(&r, get(path)).await.0, StatusCode::OK, "{path}");
    }
    // DNS rebinding: a page from evil.example resolved to 127.0.0.1 sends its own Host.
    let req = Request::builder()
        .uri("/api/state")
        .header("host", "evil.example:8080")
        .body(Body::empty())
        .unwrap();
    let (s, text) = send(&r, req).await;
    assert_eq!(s, StatusCode::MISDIRECTED_REQUEST, "{text}");
    let req = Request::builder()
        .uri("/api/state")
        .body(Body::empty())
        .unwrap();
    assert_eq!(send(&r, req).await.0, StatusCode::MISDIRECTED_REQUEST);
}

#[tokio::test]
async fn a_command_from_another_origin_is_refused_before_it_reaches_the_link() {
    let (_, r) = app(false).await;
    let req = Request::builder()
        .method("POST")
        .uri("/api/command")
        .header("host", HOST)
        .header("origin", "http://evil.example")
        .header("content-type", "application/json")
        .body(Body::from(r#"{"action":"abort"}"#))
        .unwrap();
    let (s, text) = send(&r, req).await;
    assert_eq!(s, StatusCode::FORBIDDEN, "{text}");
    assert!(text.contains("evil.example"), "{text}");
    // A form post (no JSON content type) is not a JSON body either.
    let req = Request::builder()
        .method("POST")
        .uri("/api/command")
        .header("host", HOST)
        .header("content-type", "application/x-www-form-urlencoded")
        .body(Body::from("action=abort"))
        .unwrap();
    let (s, text) = send(&r, req).await;
    assert_eq!(s, StatusCode::UNSUPPORTED_MEDIA_TYPE, "{text}");
}

#[tokio::test]
async fn beyond_loopback_everything_needs_the_token() {
    let (_, r) = app(true).await;
    for path in ["/", "/app.js", "/api/state", "/ws"] {
        let (s, text) = send(&r, get(path)).await;
        assert_eq!(s, StatusCode::UNAUTHORIZED, "{path}: {text}");
    }
    // A wrong token at login.
    let (s, _) = send(&r, get("/?token=00112233445566778899aabbccddeefe")).await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    // The right one: a cookie that scripts cannot read and other sites do not send.
    let res = tower::ServiceExt::oneshot(r.clone(), get(&format!("/?token={TOKEN}")))
        .await
        .unwrap();
    assert_eq!(res.status(), StatusCode::SEE_OTHER);
    let cookie = res.headers()["set-cookie"].to_str().unwrap().to_string();
    assert!(
        cookie.contains("HttpOnly") && cookie.contains("SameSite=Strict"),
        "{cookie}"
    );
    assert_eq!(res.headers()["location"], "/");
    let pair = cookie.split(';').next().unwrap().to_string();
    let req = Request::builder()
        .uri("/api/state")
        .header("host", "10.0.0.2:8080")
        .header("cookie", pair)
        .body(Body::empty())
        .unwrap();
    let (s, text) = send(&r, req).await;
    assert_eq!(s, StatusCode::OK, "{text}");
    let req = Request::builder()
        .uri("/api/state")
        .header("host", "10.0.0.2:8080")
        .header("authorization", format!("Bearer {TOKEN}"))
        .body(Body::empty())
        .unwrap();
    assert_eq!(send(&r, req).await.0, StatusCode::OK);
}

#[tokio::test]
async fn answers_carry_the_security_headers() {
    let (_, r) = app(false).await;
    let res = tower::ServiceExt::oneshot(r.clone(), get("/"))
        .await
        .unwrap();
    let h = res.headers();
    assert!(
        h["content-security-policy"]
            .to_str()
            .unwrap()
            .contains("default-src 'self'")
    );
    assert!(
        h["content-security-policy"]
            .to_str()
            .unwrap()
            .contains("frame-ancestors 'none'")
    );
    assert_eq!(h["x-frame-options"], "DENY");
    assert_eq!(h["x-content-type-options"], "nosniff");
}
