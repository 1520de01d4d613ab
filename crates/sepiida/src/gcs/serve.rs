//! `gcs serve`: the web ground station (crate `sepiida-gcs-web`), started with this
//! command's link options (--vehicle, --listen, --key, --timeout, --retries).

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{Context, anyhow};
use clap::Args;
use sepiida_gcs_web::station::LinkConfig;
use sepiida_link::{SignatureClock, SigningKey, SigningSetup};

use super::Fail;
use super::session::Endpoints;
use crate::inputs::load_vehicle;

#[derive(Debug, Args)]
pub struct ServeArgs {
    /// Where to serve the page. Loopback by default; any other address prints a login
    /// token that every browser must present (the URL it prints carries it).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:8080")]
    http: SocketAddr,
    /// Vehicle file missions are checked and predicted against (default: the built-in
    /// paper vehicle).
    #[arg(long, value_name = "FILE")]
    vehicle_file: Option<PathBuf>,
    /// Folder for logs downloaded from the vehicle (resumed from what is there).
    #[arg(long, value_name = "DIR", default_value = "gcs-logs")]
    logs_dir: PathBuf,
}

pub fn run(ep: &Endpoints, a: ServeArgs) -> Result<(), Fail> {
    let (listen, vehicle) = ep.addresses()?;
    let signing = match &ep.key {
        None => None,
        Some(path) => {
            let key = SigningKey::load(path)
                .context("--key: the signing key (make one with `sepiida gcs key generate FILE`)")
                .map_err(Fail::bad_input)?;
            let unix_s = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_or(0.0, |d| d.as_secs_f64());
            Some(SigningSetup {
                key,
                // One link id per process, as for the other gcs commands: a `gcs watch`
                // beside the web station signs a stream of its own.
                link_id: (std::process::id() % 255 + 1) as u8,
                clock: SignatureClock::from_unix_s(unix_s),
            })
        }
    };
    let (vehicle_model, origin) =
        load_vehicle(a.vehicle_file.as_deref()).map_err(|f| Fail::bad_input(anyhow!("{:#}", f)))?;
    let signing_on = signing.is_some();
    let cfg = sepiida_gcs_web::Config {
        link: LinkConfig {
            vehicle,
            listen,
            signing,
            retry: ep.retry,
        },
        http: a.http,
        vehicle: vehicle_model,
        vehicle_origin: origin.to_string(),
        logs_dir: a.logs_dir.clone(),
    };
    sepiida_gcs_web::serve_blocking(cfg, |s| {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        // The first line is what a supervisor or a test waits for.
        let _ = writeln!(out, "serving {}", s.url());
        let _ = writeln!(
            out,
            "vehicle {vehicle}, signing {}, logs to {}",
            if signing_on { "on" } else { "off (commands are refused by a vehicle started with --key)" },
            a.logs_dir.display()
        );
        if s.token.is_some() {
            let _ = writeln!(
                out,
                "bound beyond loopback: every browser needs the token in that address (keep it to the crew)"
            );
        }
        let _ = out.flush();
    })
    .map_err(Fail::other)
}
