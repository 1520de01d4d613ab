//! The Sepiida web ground station (`sepiida gcs serve`): one process keeps the MAVLink
//! session with the vehicle (and the signing key: the browser never sees it) and serves a
//! page to any number of browsers over HTTP, with a WebSocket for the live data.
//!
//! - [`station`]: the link as a task: the UDP socket, the [`GroundLink`](sepiida_link::GroundLink),
//!   our heartbeat, telemetry turned into plot rows and state snapshots, and the link
//!   crate's exchanges run in lanes (an abort never waits behind a download).
//! - [`api`]: the handlers: state, parameters (list, set with the vehicle's refusal),
//!   commands, the mission editor's check, the shore-side prediction (lockstep SITL), upload
//!   and download, logs (list, download with resume and progress, the viewer's series), and
//!   the WebSocket feed.
//! - [`guard`]: who may come in (loopback by default; a login token beyond it), the
//!   same-origin rule for anything that changes something, and rate limits.
//! - [`mission`], [`logs`]: the shore's mission check and prediction, and its log folder.
//!
//! The page (`assets/`: HTML, one script, one stylesheet, and uPlot 1.6.32 with its
//! licence) is compiled into the binary: the station works with no network but the
//! vehicle's. The layout, the protocol and the measurements are in docs/web-gcs.md.
//!
//! Every browser message is treated as hostile: bodies are at most [`api::MAX_BODY_BYTES`],
//! JSON with no unknown fields, names and values checked before they reach the link, and
//! every kind of request has its own rate.
#![warn(missing_docs)]

pub mod api;
pub mod guard;
pub mod logs;
pub mod mission;
pub mod station;

use std::future::IntoFuture;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::routing::{get, post};
use sepiida_model::Vehicle;

use api::App;
use guard::Access;
use logs::LogStore;
use station::LinkConfig;

/// How often the vehicle's mission is read back to notice a change made elsewhere.
pub const MISSION_WATCH_PERIOD: Duration = Duration::from_secs(15);

/// What `sepiida gcs serve` was asked for.
#[derive(Debug, Clone)]
pub struct Config {
    /// The vehicle link.
    pub link: LinkConfig,
    /// Where to serve HTTP (port 0: any free port).
    pub http: SocketAddr,
    /// Missions are checked and predicted against this vehicle.
    pub vehicle: Vehicle,
    /// Where the vehicle file came from.
    pub vehicle_origin: String,
    /// Downloaded logs go here.
    pub logs_dir: PathBuf,
}

/// Why the station could not start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The UDP socket for the vehicle.
    #[error("cannot open the link to {vehicle} from {listen}: {source}")]
    Link {
        /// The vehicle.
        vehicle: SocketAddr,
        /// Our address.
        listen: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// The HTTP port.
    #[error("cannot serve HTTP on {addr}: {source}")]
    Http {
        /// The address.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// The login token.
    #[error("cannot make a login token: {0}")]
    Token(std::io::Error),
    /// The runtime.
    #[error("cannot start the async runtime: {0}")]
    Runtime(std::io::Error),
}

/// What the station is serving, once it is.
#[derive(Debug, Clone)]
pub struct Started {
    /// The bound HTTP address.
    pub http: SocketAddr,
    /// The login token (beyond loopback only).
    pub token: Option<String>,
}

impl Started {
    /// The address to open (with the token when there is one).
    pub fn url(&self) -> String {
        match &self.token {
            Some(t) => format!("http://{}/?token={t}", self.http),
            None => format!("http://{}/", self.http),
        }
    }
}

/// The `Host` values a loopback station answers to.
pub fn loopback_hosts(addr: SocketAddr) -> Vec<String> {
    let port = addr.port();
    let mut hosts = vec![addr.to_string(), format!("localhost:{port}")];
    if addr.is_ipv4() {
        hosts.push(format!("127.0.0.1:{port}"));
    } else {
        hosts.push(format!("[::1]:{port}"));
    }
    hosts
}

/// The router, with every route behind the guard.
pub fn router(app: Arc<App>) -> Router {
    Router::new()
        .route("/", get(api::index))
        .route("/app.js", get(api::app_js))
        .route("/style.css", get(api::style_css))
        .route("/vendor/uplot.js", get(api::uplot_js))
        .route("/vendor/uplot.css", get(api::uplot_css))
        .route("/vendor/uplot-LICENSE.txt", get(api::uplot_license))
        .route("/ws", get(api::ws))
        .route("/api/state", get(api::state))
        .route("/api/params", get(api::params))
        .route("/api/params/set", post(api::set_param))
        .route("/api/command", post(api::command))
        .route("/api/mission/check", post(api::check))
        .route("/api/mission/predict", post(api::predict))
        .route("/api/mission/upload", post(api::upload))
        .route("/api/mission/vehicle", get(api::vehicle_mission))
        .route("/api/mission/last", get(api::last_mission))
        .route("/api/logs", get(api::list_logs))
        .route("/api/logs/download", post(api::download_log))
        .route("/api/logs/file/{name}", get(api::log_file))
        .route("/api/logs/plot/{name}", get(api::log_plot))
        .layer(axum::middleware::from_fn_with_state(
            app.clone(),
            api::guard,
        ))
        .layer(DefaultBodyLimit::max(api::MAX_BODY_BYTES))
        .with_state(app)
}

/// Start the link and the HTTP server on the current runtime; `ready` is called once both
/// are bound (to print the address). Runs until `shutdown` resolves.
pub async fn serve(
    cfg: Config,
    ready: impl FnOnce(&Started),
    shutdown: impl std::future::Future<Output = ()> + Send + 'static,
) -> Result<(), ServeError> {
    let station = station::start(cfg.link.clone())
        .await
        .map_err(|source| ServeError::Link {
            vehicle: cfg.link.vehicle,
            listen: cfg.link.listen,
            source,
        })?;
    let listener = tokio::net::TcpListener::bind(cfg.http)
        .await
        .map_err(|source| ServeError::Http {
            addr: cfg.http,
            source,
        })?;
    let http = listener.local_addr().map_err(|source| ServeError::Http {
        addr: cfg.http,
        source,
    })?;
    let access = if http.ip().is_loopback() {
        Access {
            token: None,
            hosts: loopback_hosts(http),
        }
    } else {
        Access {
            token: Some(guard::new_token().map_err(ServeError::Token)?),
            hosts: Vec::new(),
        }
    };
    let started = Started {
        http,
        token: access.token.clone(),
    };
    let app = Arc::new(App::new(
        station,
        access,
        cfg.vehicle,
        cfg.vehicle_origin,
        LogStore::new(cfg.logs_dir),
    ));
    tokio::spawn(api::watch_mission(app.clone(), MISSION_WATCH_PERIOD));
    ready(&started);
    // Open WebSockets never end by themselves: after the signal, requests in flight get a
    // second to finish, then the server stops.
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    tokio::spawn(async move {
        shutdown.await;
        let _ = stop_tx.send(true);
    });
    let (mut graceful, mut hard) = (stop_rx.clone(), stop_rx);
    let server = axum::serve(listener, router(app)).with_graceful_shutdown(async move {
        let _ = graceful.wait_for(|s| *s).await;
    });
    tokio::select! {
        r = server.into_future() => r.map_err(|source| ServeError::Http { addr: http, source }),
        _ = async move {
            let _ = hard.wait_for(|s| *s).await;
            tokio::time::sleep(Duration::from_secs(1)).await;
        } => Ok(()),
    }
}

/// [`serve`] on a runtime of its own, until SIGINT or SIGTERM.
pub fn serve_blocking(cfg: Config, ready: impl FnOnce(&Started)) -> Result<(), ServeError> {
    // Two workers: the link task, the handlers and the WebSockets are light; predictions
    // and log reading go to the blocking pool.
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(ServeError::Runtime)?;
    rt.block_on(serve(cfg, ready, stop_signal()))
}

async fn stop_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => {}
                    _ = term.recv() => {}
                }
            }
            Err(_) => {
                let _ = tokio::signal::ctrl_c().await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
    }
}
