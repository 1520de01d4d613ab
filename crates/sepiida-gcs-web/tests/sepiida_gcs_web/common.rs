//! A station for the tests: the router with a loopback or token guard, against a vehicle
//! address where nothing listens, or against [`FakeVehicle`]: the real vehicle-side link
//! and flight software on a simulated plant, stepped in real time on a thread.

use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use axum::Router;
use axum::body::Body;
use axum::http::{Request, StatusCode};
use sepiida_fsw::params::Registry;
use sepiida_gcs_web::api::App;
use sepiida_gcs_web::guard::Access;
use sepiida_gcs_web::logs::LogStore;
use sepiida_gcs_web::station::{self, LinkConfig};
use sepiida_gcs_web::{loopback_hosts, router};
use sepiida_link::{GliderMode, MemoryFiles, Retry, VehicleConfig, VehicleLink};
use sepiida_model::{PAPER_VEHICLE_TOML, Vehicle};
use sepiida_sim::sitl::{Sitl, SitlConfig};
use tower::ServiceExt;

pub const HOST: &str = "127.0.0.1:8080";
pub const TOKEN: &str = "00112233445566778899aabbccddeeff";

pub fn vehicle() -> Vehicle {
    Vehicle::from_toml_str(PAPER_VEHICLE_TOML).unwrap()
}

/// A UDP port nothing listens on.
pub fn closed_port() -> SocketAddr {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    let a = s.local_addr().unwrap();
    drop(s);
    a
}

/// An app and its router; `token`: beyond loopback, else loopback on [`HOST`].
pub async fn app_for(
    vehicle_addr: SocketAddr,
    token: bool,
    hosts: Vec<String>,
) -> (Arc<App>, Router) {
    let st = station::start(LinkConfig {
        vehicle: vehicle_addr,
        listen: "127.0.0.1:0".parse().unwrap(),
        signing: None,
        retry: Retry {
            timeout_s: 0.3,
            attempts: 3,
        },
    })
    .await
    .unwrap();
    let access = if token {
        Access {
            token: Some(TOKEN.into()),
            hosts: vec![],
        }
    } else {
        Access { token: None, hosts }
    };
    let dir = std::env::temp_dir().join(format!("sepiida-gcs-web-test-{}", std::process::id()));
    let app = Arc::new(App::new(
        st,
        access,
        vehicle(),
        "paper vehicle".into(),
        LogStore::new(dir),
    ));
    (app.clone(), router(app))
}

pub async fn app(token: bool) -> (Arc<App>, Router) {
    app_for(closed_port(), token, loopback_hosts(HOST.parse().unwrap())).await
}

/// One request through the router; the status and the body as text.
pub async fn send(r: &Router, req: Request<Body>) -> (StatusCode, String) {
    let res = r.clone().oneshot(req).await.unwrap();
    let status = res.status();
    let body = axum::body::to_bytes(res.into_body(), 1 << 24)
        .await
        .unwrap();
    (status, String::from_utf8_lossy(&body).into_owned())
}

pub fn get(path: &str) -> Request<Body> {
    Request::builder()
        .uri(path)
        .header("host", HOST)
        .body(Body::empty())
        .unwrap()
}

pub fn post(path: &str, body: impl Into<String>) -> Request<Body> {
    Request::builder()
        .method("POST")
        .uri(path)
        .header("host", HOST)
        .header("origin", format!("http://{HOST}"))
        .header("content-type", "application/json")
        .body(Body::from(body.into()))
        .unwrap()
}

pub fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

/// The vehicle side, in process: telemetry at the real rates, parameters, commands and
/// files over the real `VehicleLink`, the flight software on the simulated plant, one
/// cycle per 20 ms of wall time. Stops when dropped.
pub struct FakeVehicle {
    pub addr: SocketAddr,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl FakeVehicle {
    pub fn start() -> FakeVehicle {
        let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
        socket
            .set_read_timeout(Some(Duration::from_millis(5)))
            .unwrap();
        let addr = socket.local_addr().unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        let thread = std::thread::spawn(move || {
            let mut sitl = Sitl::new(SitlConfig::idle(vehicle(), Registry::default(), 2.0));
            let mut link = VehicleLink::new(VehicleConfig::default());
            let mut files = MemoryFiles::new();
            let mut peer: Option<SocketAddr> = None;
            let mut out = Vec::new();
            let mut streamed = Vec::new();
            let mut buf = [0u8; 2048];
            let started = Instant::now();
            let mut next = 0.0;
            while !stop2.load(Ordering::Relaxed) {
                let now = started.elapsed().as_secs_f64();
                if let Ok((n, from)) = socket.recv_from(&mut buf) {
                    peer = Some(from);
                    link.receive(now, &buf[..n], sitl.flight_software(), &mut files, &mut out);
                }
                if now >= next {
                    next += 0.02;
                    let (rec, _) = sitl.step().unwrap();
                    let mode = GliderMode::of(sitl.flight_software().mode());
                    link.telemetry(now, mode, &rec, &mut out);
                }
                // Lists and downloads are streams, sent as their budget allows; one peer
                // here, so every frame goes to it.
                link.poll(now, sitl.flight_software(), &mut files, &mut streamed);
                out.extend(streamed.drain(..).map(|((), frame)| frame));
                if let Some(p) = peer {
                    for d in out.drain(..) {
                        let _ = socket.send_to(&d, p);
                    }
                } else {
                    out.clear();
                }
            }
        });
        FakeVehicle {
            addr,
            stop,
            thread: Some(thread),
        }
    }
}

impl Drop for FakeVehicle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
