//! What every request passes: the login, the guard, the security headers.

use super::App;
use crate::guard::COOKIE;
use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use std::sync::Arc;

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
