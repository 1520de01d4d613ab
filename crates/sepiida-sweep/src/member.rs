//! One member: the base documents with the member's values set, run, and reduced to its
//! metrics as the samples stream past (nothing of the time series is kept).

use sepiida_fsw::Event;
use sepiida_fsw::params::{ParamError, Registry};
use sepiida_model::{Vehicle, idx};
use sepiida_sim::sitl::{Sitl, SitlConfig, SitlEnd};
use sepiida_sim::{Scenario, Simulation};
use toml::Table;

use crate::plan::Member;
use crate::spec::{Base, Metric, MetricKind, Series, Spec, Target, set_number};

/// What a member that ran gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Why the run ended: `end of scenario`, `surfaced`, `complete`, `aborted and
    /// surfaced`, `time cap`…
    pub end: String,
    /// When it ended (s).
    pub end_time_s: f64,
    /// The flight software's abort cause (SITL), if it aborted.
    pub abort_cause: Option<String>,
    /// When it aborted (s).
    pub abort_time_s: Option<f64>,
    /// Deepest depth over the samples (m).
    pub max_depth_m: f64,
    /// Time with |α| beyond α_max at speed (s; open-loop scenarios, at step resolution).
    pub time_outside_envelope_s: Option<f64>,
    /// The spec's metrics, in its order.
    pub metrics: Vec<f64>,
    /// The decimated time series (`[series]`), row after row of the kept columns; empty
    /// without `[series]` (and in rows read back from a results file, which holds none).
    pub series: Vec<f64>,
}

/// Why a member gave no outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct MemberError {
    /// The member's values make an invalid vehicle, scenario, mission or parameter set: the
    /// sweep asked for an input that is refused (`sepiida sweep` exits 2), not a run that
    /// failed (an integration error, a panic in the model).
    pub invalid_input: bool,
    /// What is wrong, in the one form of an invalid input where it is one.
    pub message: String,
}

impl MemberError {
    /// The member's input is refused.
    pub fn input(message: impl std::fmt::Display) -> Self {
        MemberError {
            invalid_input: true,
            message: message.to_string(),
        }
    }

    /// The member's run failed.
    pub fn run(message: impl std::fmt::Display) -> Self {
        MemberError {
            invalid_input: false,
            message: message.to_string(),
        }
    }
}

impl std::fmt::Display for MemberError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// One row of the results: a member and what it gave, or why it failed.
#[derive(Debug, Clone, PartialEq)]
pub struct MemberResult {
    /// Index in the sweep.
    pub member: u64,
    /// Its seed.
    pub seed: u64,
    /// Its parameter values.
    pub values: Vec<f64>,
    /// Metrics, or the error that stopped it.
    pub outcome: Result<Outcome, MemberError>,
}

/// Run one member. Never panics and never fails as a whole: an invalid combination of
/// values, a failed integration or a panic inside the model becomes the member's error.
pub fn run_member(spec: &Spec, member: &Member) -> MemberResult {
    let outcome =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_inner(spec, member)))
            .unwrap_or_else(|panic| {
                let text = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                Err(MemberError::run(format!("the simulator panicked: {text}")))
            });
    MemberResult {
        member: member.index,
        seed: member.seed,
        values: member.values.clone(),
        outcome,
    }
}

/// A scenario member ready to run: its simulation and what its rows need.
struct Prepared {
    sim: Simulation,
    vehicle: Vehicle,
    rest_pitch: bool,
}

/// The spec's base scenario on the base vehicle: the timing that members are batched
/// against ([`sepiida_sim::can_batch`]). None for a mission, or if the base does not load
/// (then every member runs alone and reports its own error).
pub fn reference_scenario(spec: &Spec) -> Option<Scenario> {
    let Base::Scenario { doc, .. } = &spec.base else {
        return None;
    };
    let vehicle = Vehicle::from_toml_str(&toml::to_string(&spec.vehicle_doc).ok()?).ok()?;
    Scenario::from_toml_str(&toml::to_string(doc).ok()?, &vehicle).ok()
}

/// Run scenario members together through the batch integrator ([`sepiida_sim::run_batch`]):
/// the same rows as [`run_member`] on each, to the batch integrator's bound (docs/sweep.md).
/// Members of a mission, and any member whose scenario does not share `reference`'s timing,
/// run alone. A panic anywhere reruns the members one at a time, so that it lands on the
/// member that caused it.
pub fn run_members(spec: &Spec, members: &[Member], reference: &Scenario) -> Vec<MemberResult> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_members_inner(spec, members, reference)
    }))
    .unwrap_or_else(|_| members.iter().map(|m| run_member(spec, m)).collect())
}

fn run_members_inner(spec: &Spec, members: &[Member], reference: &Scenario) -> Vec<MemberResult> {
    let mut outcomes: Vec<Option<Result<Outcome, MemberError>>> = vec![None; members.len()];
    let mut ready: Vec<(usize, Prepared)> = Vec::new();
    for (i, m) in members.iter().enumerate() {
        match prepare(spec, m) {
            Ok(Some(p)) => ready.push((i, p)),
            Ok(None) => outcomes[i] = Some(run_inner(spec, m)),
            Err(e) => outcomes[i] = Some(Err(e)),
        }
    }
    let (index, prepared): (Vec<usize>, Vec<Prepared>) = ready.into_iter().unzip();
    let mut sims: Vec<Simulation> = Vec::with_capacity(prepared.len());
    let mut rows: Vec<(Vehicle, bool)> = Vec::with_capacity(prepared.len());
    for p in prepared {
        sims.push(p.sim);
        rows.push((p.vehicle, p.rest_pitch));
    }
    let mut accs: Vec<Accumulator> = sims.iter().map(|_| Accumulator::new(spec)).collect();
    let mut row = Vec::with_capacity(spec.columns.len());
    let results = sepiida_sim::run_batch(&mut sims, reference, |k, s| {
        let (vehicle, rest_pitch) = &rows[k];
        sepiida_sim::columns::row(s, vehicle, *rest_pitch, &mut row);
        accs[k].push(&row, s.state[idx::Z]);
    });
    for ((i, acc), r) in index.into_iter().zip(accs).zip(results) {
        outcomes[i] = Some(
            r.map(|summary| scenario_outcome(&summary, acc))
                .map_err(|e| MemberError::run(format!("integration: {e}"))),
        );
    }
    members
        .iter()
        .zip(outcomes)
        .map(|(m, o)| MemberResult {
            member: m.index,
            seed: m.seed,
            values: m.values.clone(),
            outcome: o.expect("every member ran"),
        })
        .collect()
}

fn scenario_outcome(summary: &sepiida_sim::Summary, mut acc: Accumulator) -> Outcome {
    Outcome {
        end: summary.stop.to_string(),
        end_time_s: summary.duration_s,
        abort_cause: None,
        abort_time_s: None,
        max_depth_m: acc.max_depth_m,
        time_outside_envelope_s: Some(summary.time_outside_envelope_s),
        series: std::mem::take(&mut acc.series),
        metrics: acc.finish(),
    }
}

/// A scenario member's simulation, built as [`run_member`] builds it (None: a mission).
fn prepare(spec: &Spec, member: &Member) -> Result<Option<Prepared>, MemberError> {
    let (vehicle, _, base_doc) = documents(spec, member)?;
    match &spec.base {
        Base::Scenario { doc, .. } => {
            let text =
                toml::to_string(base_doc.as_ref().unwrap_or(doc)).map_err(MemberError::run)?;
            let scenario = Scenario::from_toml_str(&text, &vehicle)
                .map_err(|e| MemberError::input(format!("scenario: {e}")))?;
            let rest_pitch = sepiida_sim::columns::has_rest_pitch(&vehicle);
            Ok(Some(Prepared {
                sim: Simulation::new(vehicle.clone(), scenario),
                vehicle,
                rest_pitch,
            }))
        }
        Base::Mission { .. } => Ok(None),
    }
}

/// The member's vehicle, flight-software parameters and edited base document (None: the
/// base unchanged).
fn documents(
    spec: &Spec,
    member: &Member,
) -> Result<(Vehicle, Registry, Option<Table>), MemberError> {
    // Set the values in copies of the base documents.
    let mut vehicle_doc: Option<Table> = None;
    let mut base_doc: Option<Table> = None;
    let mut params = spec.params.clone();
    for (p, &v) in spec.parameters.iter().zip(&member.values) {
        match &p.target {
            Target::Vehicle(path) => set_number(
                vehicle_doc.get_or_insert_with(|| spec.vehicle_doc.clone()),
                path,
                v,
                p.integer,
            ),
            Target::Scenario(path) | Target::Mission(path) => set_number(
                base_doc.get_or_insert_with(|| match &spec.base {
                    Base::Scenario { doc, .. } | Base::Mission { doc, .. } => doc.clone(),
                }),
                path,
                v,
                p.integer,
            ),
            Target::FlightSoftware(name) => params.set(name, v).map_err(|e| match e {
                // Named by the sweep's key (`params.PIT_KP`), as the spec writes it.
                ParamError::Invalid(mut invalid) => {
                    invalid.key = p.key.clone();
                    MemberError::input(invalid)
                }
                other => MemberError::input(other),
            })?,
        }
    }
    let vehicle_text = toml::to_string(vehicle_doc.as_ref().unwrap_or(&spec.vehicle_doc))
        .map_err(|e| MemberError::run(format!("vehicle: {e}")))?;
    let vehicle = Vehicle::from_toml_str(&vehicle_text)
        .map_err(|e| MemberError::input(format!("vehicle: {e}")))?;
    Ok((vehicle, params, base_doc))
}

fn run_inner(spec: &Spec, member: &Member) -> Result<Outcome, MemberError> {
    let (vehicle, params, base_doc) = documents(spec, member)?;
    let base_text =
        |doc: &Table| toml::to_string(base_doc.as_ref().unwrap_or(doc)).map_err(MemberError::run);

    let mut acc = Accumulator::new(spec);
    match &spec.base {
        Base::Scenario { doc, .. } => {
            let scenario = Scenario::from_toml_str(&base_text(doc)?, &vehicle)
                .map_err(|e| MemberError::input(format!("scenario: {e}")))?;
            let rest_pitch = sepiida_sim::columns::has_rest_pitch(&vehicle);
            let mut row = Vec::with_capacity(spec.columns.len());
            let mut sim = Simulation::new(vehicle.clone(), scenario);
            let summary = sim
                .run_streaming(
                    |_| {},
                    |s| {
                        sepiida_sim::columns::row(s, &vehicle, rest_pitch, &mut row);
                        acc.push(&row, s.state[idx::Z]);
                    },
                )
                .map_err(|e| MemberError::run(format!("integration: {e}")))?;
            Ok(Outcome {
                end: summary.stop.to_string(),
                end_time_s: summary.duration_s,
                abort_cause: None,
                abort_time_s: None,
                max_depth_m: acc.max_depth_m,
                time_outside_envelope_s: Some(summary.time_outside_envelope_s),
                series: std::mem::take(&mut acc.series),
                metrics: acc.finish(),
            })
        }
        Base::Mission {
            doc,
            max_duration_s,
            ..
        } => {
            let mission =
                sepiida_fsw::Mission::from_toml_str(&base_text(doc)?, &vehicle, params.values())
                    .map_err(|e| MemberError::input(format!("mission: {e}")))?;
            // The envelope rule of the plant's own loads, applied to the true state once a
            // control cycle (the scenario members count it at every integrator step).
            let hydro = vehicle.hydro;
            let mut cfg = SitlConfig::new(vehicle, mission, params);
            cfg.seed = member.seed;
            if let Some(cap) = max_duration_s {
                cfg.max_duration_s = *cap;
            }
            let mut abort: Option<(String, f64)> = None;
            let mut row = [0.0; crate::spec::SITL_COLUMNS.len()];
            let mut t_end = 0.0;
            let mut outside_s = 0.0;
            let end = Sitl::new(cfg)
                .run(|rec, truth| {
                    let s = &truth.state;
                    row = [
                        truth.t_s,
                        s[idx::X],
                        s[idx::Z],
                        s[idx::THETA].to_degrees(),
                        truth.q.to_degrees(),
                        s[idx::R_M] * 100.0,
                        rec.mass_command_m * 100.0,
                        s[idx::V_B] * 1e6,
                        rec.reference.map_or(f64::NAN, |r| r.pitch_rad.to_degrees()),
                        rec.depth.depth_m,
                    ];
                    acc.push(&row, s[idx::Z]);
                    if hydro.loads(truth.v1, truth.v3, truth.q).outside_envelope {
                        outside_s += truth.t_s - t_end;
                    }
                    t_end = truth.t_s;
                    if abort.is_none() {
                        for e in &rec.events {
                            if let Event::Abort(reason) = e {
                                abort = Some((reason.to_string(), rec.t_s));
                            }
                        }
                    }
                })
                .map_err(|e| MemberError::run(format!("integration: {e}")))?;
            let end = match end {
                SitlEnd::Complete => "complete".to_string(),
                SitlEnd::AbortedAndSurfaced(_) => "aborted and surfaced".to_string(),
                SitlEnd::TimeCap(mode) => format!("time cap in {mode}"),
            };
            Ok(Outcome {
                end,
                end_time_s: t_end,
                abort_cause: abort.as_ref().map(|a| a.0.clone()),
                abort_time_s: abort.map(|a| a.1),
                max_depth_m: acc.max_depth_m,
                time_outside_envelope_s: Some(outside_s),
                series: std::mem::take(&mut acc.series),
                metrics: acc.finish(),
            })
        }
    }
}

/// The metrics' running values, and the kept samples of `[series]`.
struct Accumulator<'a> {
    metrics: &'a [Metric],
    /// Per metric: the running value (last, min, max, sum or sum of squares).
    value: Vec<f64>,
    /// Per metric: how many samples counted.
    count: Vec<u64>,
    max_depth_m: f64,
    series_spec: Option<&'a Series>,
    /// Kept samples, row after row.
    series: Vec<f64>,
    /// Time of the first sample, and how many `every_s` intervals after it the next kept
    /// sample is due (a product, never a running sum: no drift over long runs).
    series_start_s: f64,
    series_next: u64,
}

impl<'a> Accumulator<'a> {
    fn new(spec: &'a Spec) -> Self {
        let metrics = &spec.metrics[..];
        let value = metrics
            .iter()
            .map(|m| match m.kind {
                MetricKind::Min => f64::INFINITY,
                MetricKind::Max => f64::NEG_INFINITY,
                _ => 0.0,
            })
            .collect();
        Accumulator {
            metrics,
            value,
            count: vec![0; metrics.len()],
            max_depth_m: f64::NEG_INFINITY,
            series_spec: spec.series.as_ref(),
            series: Vec::new(),
            series_start_s: f64::NAN,
            series_next: 0,
        }
    }

    /// Keep `row` if a `[series]` sample is due: the first one, then the first at or after
    /// each multiple of `every_s` from it (a nanosecond's slack for the round-off in
    /// sample times that are meant to land on the multiple).
    #[inline]
    fn keep(&mut self, row: &[f64]) {
        let Some(s) = self.series_spec else {
            return;
        };
        let t = row[0];
        if self.series_next == 0 {
            self.series_start_s = t;
        } else if t < self.series_start_s + (self.series_next as f64 - 1e-9) * s.every_s {
            return;
        }
        self.series.extend(s.columns.iter().map(|&c| row[c]));
        // The next multiple strictly after this sample.
        let passed = ((t - self.series_start_s) / s.every_s + 1e-9).floor();
        self.series_next = (passed.max(0.0) as u64 + 1).max(self.series_next + 1);
    }

    #[inline]
    fn push(&mut self, row: &[f64], depth_m: f64) {
        self.max_depth_m = self.max_depth_m.max(depth_m);
        self.keep(row);
        for ((m, v), n) in self
            .metrics
            .iter()
            .zip(&mut self.value)
            .zip(&mut self.count)
        {
            let x = row[m.column];
            match m.kind {
                MetricKind::Final => *v = x,
                MetricKind::Min => *v = v.min(x),
                MetricKind::Max => *v = v.max(x),
                MetricKind::Mean => *v += x,
                MetricKind::RmsError => {
                    let e = x - row[m.reference.expect("checked")];
                    if e.is_nan() {
                        continue;
                    }
                    *v += e * e;
                }
            }
            *n += 1;
        }
    }

    fn finish(self) -> Vec<f64> {
        self.metrics
            .iter()
            .zip(self.value)
            .zip(self.count)
            .map(|((m, v), n)| match m.kind {
                // No sample counted: no value.
                _ if n == 0 => f64::NAN,
                MetricKind::Mean => v / n as f64,
                MetricKind::RmsError => (v / n as f64).sqrt(),
                _ => v,
            })
            .collect()
    }
}
