//! What `gcs` prints: the status block, the watch rows, the parameter table.

use std::fmt::Write as _;
use std::io::{IsTerminal, Write};

use sepiida_fsw::params::{ParamKind, Registry};
use sepiida_link::{ParamEntry, StatusText, TelemetryValue, VehicleView};

use super::session::{Extra, Session};

/// One STATUSTEXT on a line of its own; errors and worse (aborts are EMERGENCY) start
/// with `!!` so that they stand out in a scrolling view and can be grepped.
pub fn text_line(t: &StatusText, vehicle_time_s: Option<f64>) -> String {
    let mark = if t.is_error() { "!! " } else { "   " };
    let at = vehicle_time_s.map_or_else(|| "      ".to_string(), |v| format!("{v:>6.1}"));
    format!("{mark}{at}  {:<9} {}", t.severity_name(), t.text)
}

/// True once everything `status` prints has arrived at least once.
pub fn view_is_full(v: &VehicleView) -> bool {
    v.pitch_rad.is_some()
        && v.depth_m.is_some()
        && v.pitch_healthy.is_some()
        && v.mass_cm().is_some()
        && v.bladder_cm3().is_some()
}

/// 0 for a value that rounds to zero at `prec` decimals, so that noise just below zero
/// does not print as `-0.00`.
fn no_negative_zero(x: f64, prec: usize) -> f64 {
    let rounded = format!("{:.prec$}", x.abs());
    if rounded.chars().all(|c| c == '0' || c == '.') {
        0.0
    } else {
        x
    }
}

/// `x` with an explicit sign and `prec` decimals; zero without one.
fn signed(x: f64, prec: usize) -> String {
    match no_negative_zero(x, prec) {
        0.0 => format!("{:.prec$}", 0.0),
        x => format!("{x:+.prec$}"),
    }
}

fn or_dash(v: Option<String>) -> String {
    v.unwrap_or_else(|| "—".to_string())
}

fn mode_name(v: &VehicleView) -> &'static str {
    v.mode.map_or("unknown", |m| m.name())
}

fn health(v: Option<bool>) -> &'static str {
    match v {
        Some(true) => "ok",
        Some(false) => "FAILED",
        None => "unknown",
    }
}

/// The `status` block.
pub fn status(s: &Session) -> String {
    let v = s.view();
    let mut o = String::new();
    let time = s
        .extra
        .vehicle_time_s
        .map_or_else(String::new, |t| format!(", flight software at {t:.1} s"));
    let _ = writeln!(o, "vehicle   {} (system 1{time})", s.vehicle);
    let _ = writeln!(
        o,
        "mode      {} ({})",
        mode_name(v),
        if v.armed {
            "armed: driving its actuators"
        } else {
            "disarmed: actuators held"
        }
    );
    let rate = v
        .depth_rate_m_s
        .map_or_else(String::new, |r| format!(", {} m/s (+ down)", signed(r, 2)));
    let pressure = v
        .pressure_hpa
        .map_or_else(String::new, |p| format!(", {p:.1} hPa"));
    let _ = writeln!(
        o,
        "depth     {}{rate}{pressure}",
        or_dash(v.depth_m.map(|d| format!("{d:.2} m")))
    );
    let prate = v.pitch_rate_rad_s.map_or_else(String::new, |r| {
        format!(", {}°/s", signed(r.to_degrees(), 2))
    });
    let _ = writeln!(
        o,
        "pitch     {}{prate} (+ nose up)",
        or_dash(
            v.pitch_rad
                .map(|p| format!("{}°", signed(p.to_degrees(), 1)))
        )
    );
    let mass_cmd = v
        .value(TelemetryValue::MassCmd)
        .map_or_else(String::new, |c| {
            format!(", command {} cm", signed(c as f64, 2))
        });
    let _ = writeln!(
        o,
        "mass      {}{mass_cmd}",
        or_dash(v.mass_cm().map(|m| format!("{} cm", signed(m as f64, 2))))
    );
    // Without the pump's report, the bladder line already shows the command.
    let blad_cmd = v
        .value(TelemetryValue::BladderCmd)
        .filter(|_| v.value(TelemetryValue::BladderCm3).is_some())
        .map_or_else(String::new, |c| format!(", command {c:.1} cm³"));
    let _ = writeln!(
        o,
        "bladder   {}{blad_cmd}",
        or_dash(v.bladder_cm3().map(|b| format!("{b:.1} cm³")))
    );
    let _ = writeln!(
        o,
        "battery   {}",
        or_dash(v.battery_v.map(|b| format!("{b:.2} V")))
    );
    let _ = writeln!(
        o,
        "sensors   pitch (gyro, accelerometer) {}, depth (pressure) {}",
        health(v.pitch_healthy),
        health(v.depth_healthy)
    );
    if let Some(step) = v.value(TelemetryValue::Step) {
        let step = if step < 0.0 {
            "none".to_string()
        } else {
            format!("{step}")
        };
        let missed = v
            .value(TelemetryValue::Missed)
            .map_or_else(String::new, |m| format!(", missed control deadlines {m}"));
        let _ = writeln!(o, "mission   step {step}{missed}");
    }
    let st = s.stats();
    let vehicle_errors = s.extra.vehicle_errors_comm.map_or_else(String::new, |e| {
        format!("; the vehicle counts {e} bad frames")
    });
    let _ = writeln!(
        o,
        "link      {} frames ({} bytes) in, {} CRC errors, {} malformed, {} bad signatures, \
         {} replayed or stale; signing {}{vehicle_errors}",
        st.frames_in,
        st.bytes_in,
        st.crc_errors,
        st.malformed,
        st.bad_signatures,
        st.replayed,
        if s.signing { "on" } else { "off" }
    );
    if let Some(t) = v.texts.back() {
        let _ = writeln!(o, "last text {} {}", t.severity_name(), t.text);
    }
    o
}

/// The live view: a table when stdout is a file or a pipe, one line redrawn in place on a
/// terminal.
pub struct Watch {
    tty: bool,
    header_done: bool,
}

const WATCH_HEADER: &str = "  time  mode      depth_m  pitch_deg  mass_cm  bladder_cm3  last text";

impl Watch {
    pub fn new() -> Self {
        Self {
            tty: std::io::stdout().is_terminal(),
            header_done: false,
        }
    }

    fn print(&self, line: &str) {
        let mut out = std::io::stdout().lock();
        // A closed pipe (`| head`) ends the output, not the program with a panic.
        let _ = if self.tty {
            write!(out, "\r\x1b[K{line}")
        } else {
            writeln!(out, "{line}")
        };
        let _ = out.flush();
    }

    fn header(&mut self) {
        if !self.header_done {
            self.header_done = true;
            if self.tty {
                println!("{WATCH_HEADER}");
            } else {
                self.print(WATCH_HEADER);
            }
        }
    }

    /// A STATUSTEXT as it comes.
    pub fn text(&mut self, t: &StatusText, vehicle_time_s: Option<f64>) {
        self.header();
        let line = text_line(t, vehicle_time_s);
        if self.tty {
            // Over the refreshed row, which the next row redraws below it.
            self.print(&format!("{line}\n"));
        } else {
            self.print(&line);
        }
    }

    pub fn row(&mut self, v: &VehicleView, e: &Extra, last: Option<&StatusText>, silent: bool) {
        self.header();
        self.print(&watch_row(v, e, last, silent));
    }

    pub fn finish(&self) {
        if self.tty {
            println!();
        }
    }
}

/// One row of the live view.
pub fn watch_row(v: &VehicleView, e: &Extra, last: Option<&StatusText>, silent: bool) -> String {
    let num = |x: Option<f64>, w: usize, p: usize| match x {
        Some(x) => format!("{:>w$.p$}", no_negative_zero(x, p)),
        None => format!("{:>w$}", "—"),
    };
    let mut text = last.map_or_else(String::new, |t| t.text.clone());
    if text.chars().count() > 48 {
        text = text.chars().take(47).collect::<String>() + "…";
    }
    let mode = if silent { "NO LINK" } else { mode_name(v) };
    format!(
        "{}  {:<8}  {}  {}  {}  {}  {}",
        num(e.vehicle_time_s, 6, 1),
        mode,
        num(v.depth_m, 7, 2),
        num(v.pitch_rad.map(f64::to_degrees), 9, 1),
        num(v.mass_cm().map(f64::from), 7, 2),
        num(v.bladder_cm3().map(f64::from), 11, 1),
        text
    )
}

/// `param list`: the vehicle's values, with unit and range from the registry this binary
/// was built with (a `*` marks a value that is not the default).
pub fn param_table(list: &[ParamEntry]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{:<14}{:>12}  {:>12}  {:<11}RANGE",
        "NAME", "VALUE", "DEFAULT", "UNIT"
    );
    for p in list {
        match Registry::spec(&p.name) {
            Some(spec) => {
                let changed = if p.value == spec.default { ' ' } else { '*' };
                let whole = match spec.kind {
                    ParamKind::Real => "",
                    ParamKind::Integer => " whole",
                    ParamKind::Flag => " 0/1",
                };
                let _ = writeln!(
                    o,
                    "{:<14}{:>12}{changed} {:>12}  {:<11}[{}, {}]{whole}",
                    p.name, p.value, spec.default, spec.unit, spec.min, spec.max
                );
            }
            None => {
                let _ = writeln!(
                    o,
                    "{:<14}{:>12}   (not known to this sepiida)",
                    p.name, p.value
                );
            }
        }
    }
    let _ = writeln!(o, "{} parameters", list.len());
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use sepiida_link::mavlink::dialects::common::{MavParamType, MavSeverity};

    #[test]
    fn aborts_stand_out() {
        let t = StatusText {
            severity: MavSeverity::MAV_SEVERITY_EMERGENCY,
            text: "ABORT operator: commanded".into(),
            t_s: 0.0,
        };
        assert!(text_line(&t, Some(12.0)).starts_with("!! "));
        let info = StatusText {
            severity: MavSeverity::MAV_SEVERITY_INFO,
            ..t
        };
        assert!(!text_line(&info, None).contains("!!"));
    }

    #[test]
    fn changed_parameters_are_marked() {
        let list = [ParamEntry {
            name: "PIT_KP".into(),
            value: 0.35,
            index: 1,
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }];
        let t = param_table(&list);
        assert!(t.contains("0.35*"), "{t}");
        assert!(t.contains("[0, 2]"), "{t}");
        assert!(t.ends_with("1 parameters\n"), "{t}");
    }

    #[test]
    fn no_negative_zero() {
        assert_eq!(signed(-0.0004, 2), "0.00");
        assert_eq!(signed(-0.006, 2), "-0.01");
        assert_eq!(signed(0.2, 1), "+0.2");
    }

    #[test]
    fn an_empty_view_prints_dashes() {
        let row = watch_row(&VehicleView::default(), &Extra::default(), None, true);
        assert!(row.contains("NO LINK"), "{row}");
        assert!(row.contains('—'), "{row}");
    }
}
