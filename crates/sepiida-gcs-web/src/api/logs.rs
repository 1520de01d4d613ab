//! The vehicle's logs: the list, resumable downloads to the shore, the file and its plot.

use super::{Answer, App, bad_json, fail, job_error, link_error, ok, too_fast};
use crate::logs::{self, MAX_LOG_BYTES};
use crate::station::Lane;
use axum::Json;
use axum::extract::rejection::JsonRejection;
use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use sepiida_link::ftp::{LOG_DIR, MAX_DATA};
use sepiida_link::{FtpDownload, FtpList};
use sepiida_model::validate::{Invalid, quoted};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::sync::Arc;

/// A log download's progress.
#[derive(Debug, Clone, Serialize)]
pub struct DownloadState {
    /// Bytes held.
    pub got: u64,
    /// Size the vehicle announced.
    pub size: Option<u64>,
    /// Running, done or failed.
    pub state: DownloadStatus,
    /// Where the download started (resumed from), bytes.
    pub resumed_at: u64,
}

/// Where a download stands. The page reads it as text (`app.js`: `=== "running"`,
/// `=== "done"`, `startsWith("failed")`), so it is written `running`, `done` or
/// `failed: <why>`, the Display text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DownloadStatus {
    /// Under way.
    Running,
    /// The whole log is on the shore.
    Done,
    /// Stopped, and why.
    Failed(String),
}

impl std::fmt::Display for DownloadStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DownloadStatus::Running => f.write_str("running"),
            DownloadStatus::Done => f.write_str("done"),
            DownloadStatus::Failed(why) => write!(f, "failed: {why}"),
        }
    }
}

impl Serialize for DownloadStatus {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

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
        if m.downloads
            .get(&name)
            .is_some_and(|d| d.state == DownloadStatus::Running)
        {
            return fail(
                StatusCode::CONFLICT,
                format!("{name} is already downloading"),
            );
        }
        if m.downloads
            .values()
            .filter(|d| d.state == DownloadStatus::Running)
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
                state: DownloadStatus::Running,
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
            d.state = DownloadStatus::Done;
        }
        Err(e) => d.state = DownloadStatus::Failed(e),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The JSON carries each status as the text the page compares it with.
    #[test]
    fn a_download_status_is_written_as_the_page_reads_it() {
        let page = include_str!("../../assets/app.js");
        for (status, json, page_test) in [
            (
                DownloadStatus::Running,
                "running",
                r#"d.state === "running""#,
            ),
            (DownloadStatus::Done, "done", r#"d.state === "done""#),
            (
                DownloadStatus::Failed("no answer".into()),
                "failed: no answer",
                r#"d.state.startsWith("failed")"#,
            ),
        ] {
            let d = DownloadState {
                got: 1,
                size: Some(2),
                state: status,
                resumed_at: 0,
            };
            assert_eq!(serde_json::to_value(&d).unwrap()["state"], json);
            assert!(
                page.contains(page_test),
                "app.js no longer tests {page_test}"
            );
        }
    }
}
