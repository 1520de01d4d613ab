//! The page's own files, embedded in the binary.

use axum::http::header;
use axum::response::{IntoResponse, Response};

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
        include_bytes!("../../assets/index.html"),
    )
}

/// `GET /app.js`.
pub async fn app_js() -> Response {
    asset(
        "text/javascript; charset=utf-8",
        include_bytes!("../../assets/app.js"),
    )
}

/// `GET /style.css`.
pub async fn style_css() -> Response {
    asset(
        "text/css; charset=utf-8",
        include_bytes!("../../assets/style.css"),
    )
}

/// `GET /vendor/uplot.js` (uPlot 1.6.32, MIT).
pub async fn uplot_js() -> Response {
    asset(
        "text/javascript; charset=utf-8",
        include_bytes!("../../assets/vendor/uplot-1.6.32/uPlot.iife.min.js"),
    )
}

/// `GET /vendor/uplot.css`.
pub async fn uplot_css() -> Response {
    asset(
        "text/css; charset=utf-8",
        include_bytes!("../../assets/vendor/uplot-1.6.32/uPlot.min.css"),
    )
}

/// `GET /vendor/uplot-LICENSE.txt`.
pub async fn uplot_license() -> Response {
    asset(
        "text/plain; charset=utf-8",
        include_bytes!("../../assets/vendor/uplot-1.6.32/LICENSE"),
    )
}
