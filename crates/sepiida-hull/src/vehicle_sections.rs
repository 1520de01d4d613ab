//! The vehicle file's hull-design sections: `[[lifting_surface]]` (one table per pair of fins
//! or wings) and `[pressure_hull]`, in the units a person writes (mm, degrees, MPa, GPa),
//! validated here and returned in SI units.
//!
//! The dynamics do not use these sections; `sepiida hull` does. Both are optional: a vehicle
//! file without `[[lifting_surface]]` is a bare hull, one without `[pressure_hull]` is rated
//! with [`PressureHullSpec::default_choices`], which the report says. Inside a table every
//! key is required, except where one of two ways to say a thing is to be chosen:
//! `root_leading_edge_mm` or `quarter_chord_mm`, `orientation` or `roll_deg`, `section` or
//! `thickness_ratio`, and `material` or the three `yield_mpa`, `youngs_gpa`, `poisson`.
//!
//! ```toml
//! [[lifting_surface]]
//! name = "stern planes"
//! root_chord_mm = 74.0
//! tip_chord_mm = 74.0
//! span_mm = 85.7          # one panel, from the hull surface to the tip
//! sweep_deg = 0.0         # leading edge, positive back
//! root_leading_edge_mm = 1221.0   # aft of the nose tip; or quarter_chord_mm (of the mean chord)
//! orientation = "horizontal"      # or "vertical", or roll_deg = 30.0 from the x–y plane
//! section = "NACA0012"            # symmetric NACA 00xx, or thickness_ratio = 0.12
//! ```

use serde::Deserialize;
use thiserror::Error;

use crate::end_cap::{EdgeSupport, EndCap};
use crate::geometry::MyringHull;
use crate::lifting_surface::{LiftingSurface, Orientation};
use crate::pressure_hull::{CollapseInputs, Material, Tube};
use crate::tail_shell::TailShell;
use crate::{AftClosure, PressureHull};

/// Why a hull-design section could not be read.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SectionError {
    /// Not TOML, a wrong type, a missing or unknown key; the parser's message has the line.
    #[error("{0}")]
    Parse(String),
    /// A value outside what the formulas or the hull allow.
    #[error("`{key}` = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Dotted key, e.g. `lifting_surface[0].span_mm`.
        key: String,
        /// The value as written.
        value: f64,
        /// The allowed range with its unit.
        allowed: String,
    },
    /// Any other inconsistency, named.
    #[error("`{key}`: {message}")]
    Invalid {
        /// Dotted key.
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

/// The sections, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSections {
    /// The pairs of fins and wings, in file order.
    pub surfaces: Vec<LiftingSurface>,
    /// The pressure hull, if the file describes it.
    pub pressure_hull: Option<PressureHullSpec>,
}

/// What closes the nose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoseCapKind {
    /// A hemispherical head of the body's diameter.
    Hemisphere,
    /// A flat plate across the tube's bore.
    Flat(EdgeSupport),
}

/// What closes the body aft.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AftClosureKind {
    /// The tail shell carries the pressure.
    Tail,
    /// A flat bulkhead across the bore; the tail free-floods.
    Flat(EdgeSupport),
}

/// The `[pressure_hull]` table in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureHullSpec {
    /// Hull material.
    pub material: Material,
    /// Wall of the body tube (m).
    pub wall_m: f64,
    /// Length of the tube between the parts that hold it round (m).
    pub unsupported_length_m: f64,
    /// Ovality and fabrication factor.
    pub collapse: CollapseInputs,
    /// The nose cap.
    pub nose_cap: NoseCapKind,
    /// Its wall or thickness (m).
    pub nose_cap_thickness_m: f64,
    /// The aft closure.
    pub aft_closure: AftClosureKind,
    /// The tail's wall or the bulkhead's thickness (m).
    pub aft_thickness_m: f64,
}

/// The wall of 6 in schedule 5 pipe, 0.109 in (m): the default wall of a file without
/// `[pressure_hull]`, an estimate (the paper gives none).
pub const DEFAULT_WALL_M: f64 = 0.109 * 0.0254;

impl PressureHullSpec {
    /// The choices used when the file has no `[pressure_hull]`, each stated in docs/hull.md
    /// §6: aluminium 6061-T6, a 2.77 mm wall everywhere (6 in schedule 5 pipe), the cylinder
    /// b − b2 between the nose and the flange as the unsupported length, f0 = 0.005 and
    /// α_fab = 1, a hemispherical nose and the tail carrying the pressure.
    pub fn default_choices(hull: &MyringHull) -> Self {
        Self {
            material: Material::aluminium_6061_t6(),
            wall_m: DEFAULT_WALL_M,
            unsupported_length_m: hull.mid_length_m - hull.flange_length_m,
            collapse: CollapseInputs::default_choices(),
            nose_cap: NoseCapKind::Hemisphere,
            nose_cap_thickness_m: DEFAULT_WALL_M,
            aft_closure: AftClosureKind::Tail,
            aft_thickness_m: DEFAULT_WALL_M,
        }
    }

    /// The pressure hull of `hull` so described: the tube and a hemisphere of radius d/2,
    /// flat plates across the bore d/2 − t.
    pub fn build(&self, hull: &MyringHull) -> PressureHull {
        let r = 0.5 * hull.diameter_m;
        let bore = r - self.wall_m;
        let nose = match self.nose_cap {
            NoseCapKind::Hemisphere => EndCap::Hemisphere {
                outer_radius_m: r,
                wall_m: self.nose_cap_thickness_m,
            },
            NoseCapKind::Flat(edge) => EndCap::FlatPlate {
                radius_m: bore,
                thickness_m: self.nose_cap_thickness_m,
                edge,
            },
        };
        let aft = match self.aft_closure {
            AftClosureKind::Tail => AftClosure::Tail(TailShell::of(hull, self.aft_thickness_m)),
            AftClosureKind::Flat(edge) => AftClosure::Bulkhead(EndCap::FlatPlate {
                radius_m: bore,
                thickness_m: self.aft_thickness_m,
                edge,
            }),
        };
        PressureHull {
            material: self.material.clone(),
            tube: Tube {
                outer_radius_m: r,
                wall_m: self.wall_m,
                unsupported_length_m: self.unsupported_length_m,
            },
            collapse: self.collapse,
            nose,
            aft,
        }
    }
}

// ---------------------------------------------------------------------------------------
// The file as written.

#[derive(Debug, Deserialize)]
struct File {
    // The other tables belong to the vehicle model, which checks them.
    #[serde(default)]
    lifting_surface: Vec<SurfaceEntry>,
    pressure_hull: Option<PressureEntry>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SurfaceEntry {
    name: String,
    root_chord_mm: f64,
    tip_chord_mm: f64,
    span_mm: f64,
    sweep_deg: f64,
    root_leading_edge_mm: Option<f64>,
    quarter_chord_mm: Option<f64>,
    orientation: Option<String>,
    roll_deg: Option<f64>,
    section: Option<String>,
    thickness_ratio: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PressureEntry {
    material: Option<String>,
    yield_mpa: Option<f64>,
    youngs_gpa: Option<f64>,
    poisson: Option<f64>,
    wall_mm: f64,
    unsupported_length_mm: f64,
    ovality: f64,
    fabrication_factor: f64,
    nose_cap: String,
    nose_cap_thickness_mm: f64,
    aft_closure: String,
    aft_thickness_mm: f64,
}

fn range(key: String, value: f64, lo: f64, hi: f64, allowed: &str) -> Result<f64, SectionError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(SectionError::OutOfRange {
            key,
            value,
            allowed: allowed.into(),
        })
    }
}

fn positive(key: String, value: f64, hi: f64, unit: &str) -> Result<f64, SectionError> {
    if value.is_finite() && value > 0.0 && value <= hi {
        Ok(value)
    } else {
        Err(SectionError::OutOfRange {
            key,
            value,
            allowed: format!("(0, {hi}] {unit}"),
        })
    }
}

/// The thickness ratio of a symmetric NACA four-digit section "NACA 00xx" (case and spaces
/// ignored).
pub fn naca_thickness_ratio(section: &str) -> Option<f64> {
    let s: String = section
        .chars()
        .filter(|c| !c.is_whitespace() && *c != '-')
        .collect::<String>()
        .to_ascii_uppercase();
    let digits = s.strip_prefix("NACA")?;
    if digits.len() != 4 || !digits.starts_with("00") {
        return None;
    }
    let t: u32 = digits[2..].parse().ok()?;
    (1..=40).contains(&t).then(|| f64::from(t) / 100.0)
}

/// Which of two ways to give a thing the file chose.
enum Either<A, B> {
    First(A),
    Second(B),
}

fn one_of<A, B>(
    key: &str,
    a: (&str, Option<A>),
    b: (&str, Option<B>),
) -> Result<Either<A, B>, SectionError> {
    match (a.1, b.1) {
        (Some(x), None) => Ok(Either::First(x)),
        (None, Some(y)) => Ok(Either::Second(y)),
        (Some(_), Some(_)) => Err(SectionError::Invalid {
            key: key.into(),
            message: format!("give `{}` or `{}`, not both", a.0, b.0),
        }),
        (None, None) => Err(SectionError::Invalid {
            key: key.into(),
            message: format!("give `{}` or `{}`", a.0, b.0),
        }),
    }
}

fn surface(i: usize, e: SurfaceEntry, hull_length_m: f64) -> Result<LiftingSurface, SectionError> {
    let key = |k: &str| format!("lifting_surface[{i}].{k}");
    let mm = 1e-3;
    let root = positive(key("root_chord_mm"), e.root_chord_mm, 10_000.0, "mm")?;
    let tip = range(
        key("tip_chord_mm"),
        e.tip_chord_mm,
        0.0,
        10_000.0,
        "[0, 10000] mm (0: a pointed tip)",
    )?;
    let span = positive(key("span_mm"), e.span_mm, 10_000.0, "mm")?;
    let sweep = range(
        key("sweep_deg"),
        e.sweep_deg,
        -80.0,
        80.0,
        "[-80, 80] deg (leading edge, positive back)",
    )?;
    let orientation = match one_of(
        &key("orientation"),
        ("orientation", e.orientation),
        ("roll_deg", e.roll_deg),
    )? {
        Either::First(name) => match name.to_ascii_lowercase().as_str() {
            "horizontal" => Orientation::Horizontal,
            "vertical" => Orientation::Vertical,
            other => {
                return Err(SectionError::Invalid {
                    key: key("orientation"),
                    message: format!(
                        "`{other}` is not an orientation: allowed \"horizontal\" (wings in the \
                         x–y plane), \"vertical\" (fins in the x–z plane), or roll_deg = angle \
                         from the x–y plane"
                    ),
                });
            }
        },
        Either::Second(deg) => Orientation::Roll(
            range(
                key("roll_deg"),
                deg,
                -90.0,
                90.0,
                "[-90, 90] deg from the x–y plane",
            )?
            .to_radians(),
        ),
    };
    let thickness_ratio = match one_of(
        &key("section"),
        ("section", e.section),
        ("thickness_ratio", e.thickness_ratio),
    )? {
        Either::First(name) => {
            naca_thickness_ratio(&name).ok_or_else(|| SectionError::Invalid {
                key: key("section"),
                message: format!(
                    "`{name}` is not a symmetric NACA 00xx section (0001 to 0040); give \
                 thickness_ratio for another"
                ),
            })?
        }
        Either::Second(t) => range(
            key("thickness_ratio"),
            t,
            0.0,
            0.4,
            "[0, 0.4] (thickness over chord)",
        )?,
    };
    let mut s = LiftingSurface {
        name: e.name,
        root_chord_m: root * mm,
        tip_chord_m: tip * mm,
        span_m: span * mm,
        leading_edge_sweep_rad: sweep.to_radians(),
        root_leading_edge_m: 0.0,
        orientation,
        thickness_ratio,
    };
    let hull_mm = hull_length_m / mm;
    let allowed = format!(
        "[0, {:.1}] mm: the root chord must lie on the hull, {:.1} mm long",
        hull_mm - root,
        hull_mm
    );
    s.root_leading_edge_m = match one_of(
        &key("root_leading_edge_mm"),
        ("root_leading_edge_mm", e.root_leading_edge_mm),
        ("quarter_chord_mm", e.quarter_chord_mm),
    )? {
        Either::First(le) => {
            range(
                key("root_leading_edge_mm"),
                le,
                0.0,
                hull_mm - root,
                &allowed,
            )? * mm
        }
        Either::Second(qc) => {
            let le = s.root_leading_edge_for_quarter_chord(qc * mm) / mm;
            if !(qc.is_finite() && le >= 0.0 && le <= hull_mm - root) {
                return Err(SectionError::OutOfRange {
                    key: key("quarter_chord_mm"),
                    value: qc,
                    allowed: format!(
                        "[{:.1}, {:.1}] mm: the root chord must lie on the hull, {:.1} mm long",
                        qc - le,
                        qc - le + hull_mm - root,
                        hull_mm
                    ),
                });
            }
            le * mm
        }
    };
    Ok(s)
}

fn pressure(e: PressureEntry, hull: &MyringHull) -> Result<PressureHullSpec, SectionError> {
    let key = |k: &str| format!("pressure_hull.{k}");
    let mm = 1e-3;
    let material = match (e.material, e.yield_mpa, e.youngs_gpa, e.poisson) {
        (Some(name), None, None, None) => {
            Material::by_name(&name).ok_or_else(|| SectionError::Invalid {
                key: key("material"),
                message: format!(
                    "`{name}` is not built in (built in: al6061-t6); give yield_mpa, \
                     youngs_gpa and poisson instead for another material"
                ),
            })?
        }
        (None, Some(y), Some(e_gpa), Some(nu)) => {
            let y = positive(key("yield_mpa"), y, 10_000.0, "MPa")?;
            let e_gpa = positive(key("youngs_gpa"), e_gpa, 1_000.0, "GPa")?;
            let nu = range(key("poisson"), nu, 0.0, 0.499, "[0, 0.499]")?;
            Material::new("the file's material", y * 1e6, e_gpa * 1e9, nu)
                .map_err(|err| SectionError::Parse(format!("[pressure_hull]: {err}")))?
        }
        _ => {
            return Err(SectionError::Invalid {
                key: key("material"),
                message: "give `material` (built in: al6061-t6), or all three of \
                          `yield_mpa`, `youngs_gpa` and `poisson`, not both"
                    .into(),
            });
        }
    };
    let r_mm = 0.5 * hull.diameter_m / mm;
    let wall = range(
        key("wall_mm"),
        e.wall_mm,
        1e-3,
        0.5 * r_mm,
        &format!(
            "[0.001, {:.2}] mm (at most half the outer radius)",
            0.5 * r_mm
        ),
    )?;
    let unsupported = positive(
        key("unsupported_length_mm"),
        e.unsupported_length_mm,
        100_000.0,
        "mm",
    )?;
    let collapse = CollapseInputs {
        ovality: e.ovality,
        fabrication_factor: e.fabrication_factor,
    };
    collapse.validate().map_err(|err| match err {
        crate::HullError::OutOfRange {
            field,
            value,
            allowed,
        } => SectionError::OutOfRange {
            key: key(field),
            value,
            allowed,
        },
    })?;
    let edge = |k: &str,
                name: &str,
                tail_allowed: bool|
     -> Result<Option<EdgeSupport>, SectionError> {
        match name.to_ascii_lowercase().as_str() {
            "flat-clamped" => Ok(Some(EdgeSupport::Clamped)),
            "flat-simply-supported" => Ok(Some(EdgeSupport::SimplySupported)),
            "hemisphere" if !tail_allowed => Ok(None),
            "tail" if tail_allowed => Ok(None),
            other => Err(SectionError::Invalid {
                key: key(k),
                message: format!(
                    "`{other}` is not allowed: {}, \"flat-clamped\" or \"flat-simply-supported\"",
                    if tail_allowed {
                        "\"tail\" (the tail shell carries the pressure)"
                    } else {
                        "\"hemisphere\""
                    }
                ),
            }),
        }
    };
    let thickness = |k: &str, v: f64| {
        range(
            key(k),
            v,
            1e-3,
            r_mm,
            &format!("[0.001, {r_mm:.2}] mm (at most the outer radius)"),
        )
    };
    let nose_cap = match edge("nose_cap", &e.nose_cap, false)? {
        None => NoseCapKind::Hemisphere,
        Some(s) => NoseCapKind::Flat(s),
    };
    let aft_closure = match edge("aft_closure", &e.aft_closure, true)? {
        None => AftClosureKind::Tail,
        Some(s) => AftClosureKind::Flat(s),
    };
    Ok(PressureHullSpec {
        material,
        wall_m: wall * mm,
        unsupported_length_m: unsupported * mm,
        collapse,
        nose_cap,
        nose_cap_thickness_m: thickness("nose_cap_thickness_mm", e.nose_cap_thickness_mm)? * mm,
        aft_closure,
        aft_thickness_m: thickness("aft_thickness_mm", e.aft_thickness_mm)? * mm,
    })
}

/// Read `[[lifting_surface]]` and `[pressure_hull]` from a vehicle file's text, for the hull
/// `hull` (whose length bounds where a surface may sit).
pub fn parse(text: &str, hull: &MyringHull) -> Result<VehicleSections, SectionError> {
    let file: File = toml::from_str(text).map_err(|e| SectionError::Parse(e.to_string()))?;
    let surfaces = file
        .lifting_surface
        .into_iter()
        .enumerate()
        .map(|(i, e)| surface(i, e, hull.length()))
        .collect::<Result<Vec<_>, _>>()?;
    let pressure_hull = file.pressure_hull.map(|e| pressure(e, hull)).transpose()?;
    Ok(VehicleSections {
        surfaces,
        pressure_hull,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const WINGS: &str = r#"
[vehicle]
name = "x"

[[lifting_surface]]
name = "wings"
root_chord_mm = 200.0
tip_chord_mm = 100.0
span_mm = 300.0
sweep_deg = 30.0
quarter_chord_mm = 450.0
orientation = "horizontal"
section = "NACA 0012"

[[lifting_surface]]
name = "fins"
root_chord_mm = 80.0
tip_chord_mm = 80.0
span_mm = 100.0
sweep_deg = 0.0
root_leading_edge_mm = 900.0
roll_deg = 90.0
thickness_ratio = 0.1
"#;

    #[test]
    fn two_pairs_read_in_si_units() {
        let h = MyringHull::paper();
        let s = parse(WINGS, &h).unwrap();
        assert_eq!(s.surfaces.len(), 2);
        let w = &s.surfaces[0];
        assert!((w.quarter_chord_m() - 0.45).abs() < 1e-12);
        assert_eq!(w.thickness_ratio, 0.12);
        assert!((w.leading_edge_sweep_rad - 30f64.to_radians()).abs() < 1e-15);
        let f = &s.surfaces[1];
        assert!((f.root_leading_edge_m - 0.9).abs() < 1e-15);
        assert!((f.orientation.sway_share() - 1.0).abs() < 1e-15);
        assert!(s.pressure_hull.is_none());
    }

    fn error(text: &str) -> String {
        parse(text, &MyringHull::paper()).unwrap_err().to_string()
    }

    #[test]
    fn bad_values_name_the_key_the_value_and_the_range() {
        let e = error(&WINGS.replace("span_mm = 300.0", "span_mm = -3.0"));
        assert_eq!(
            e,
            "`lifting_surface[0].span_mm` = -3 is out of range: allowed (0, 10000] mm"
        );
        let e = error(&WINGS.replace(
            "root_leading_edge_mm = 900.0",
            "root_leading_edge_mm = 1000.0",
        ));
        assert!(
            e.starts_with("`lifting_surface[1].root_leading_edge_mm` = 1000 is out of range: allowed [0, 987.1] mm"),
            "{e}"
        );
        let e = error(&WINGS.replace("section = \"NACA 0012\"", "section = \"NACA2412\""));
        assert!(
            e.contains("`NACA2412` is not a symmetric NACA 00xx section"),
            "{e}"
        );
        let e = error(&WINGS.replace(
            "roll_deg = 90.0",
            "roll_deg = 90.0\norientation = \"vertical\"",
        ));
        assert_eq!(
            e,
            "`lifting_surface[1].orientation`: give `orientation` or `roll_deg`, not both"
        );
        let e = error(&WINGS.replace("quarter_chord_mm = 450.0\n", ""));
        assert!(
            e.contains("give `root_leading_edge_mm` or `quarter_chord_mm`"),
            "{e}"
        );
        let e = error(&WINGS.replace("sweep_deg = 0.0", "sweep_deg = 0.0\nspan = 3"));
        assert!(e.contains("unknown field `span`"), "{e}");
        let e = error(&WINGS.replace("orientation = \"horizontal\"", "orientation = \"diagonal\""));
        assert!(e.contains("`diagonal` is not an orientation"), "{e}");
    }

    #[test]
    fn naca_sections() {
        assert_eq!(naca_thickness_ratio("NACA0012"), Some(0.12));
        assert_eq!(naca_thickness_ratio("naca 0009"), Some(0.09));
        assert_eq!(naca_thickness_ratio("NACA-0015"), Some(0.15));
        assert_eq!(naca_thickness_ratio("NACA2412"), None);
        assert_eq!(naca_thickness_ratio("NACA0000"), None);
        assert_eq!(naca_thickness_ratio("0012"), None);
    }

    const PRESSURE: &str = r#"
[pressure_hull]
material = "al6061-t6"
wall_mm = 3.0
unsupported_length_mm = 750.0
ovality = 0.005
fabrication_factor = 1.0
nose_cap = "hemisphere"
nose_cap_thickness_mm = 3.0
aft_closure = "flat-clamped"
aft_thickness_mm = 8.0
"#;

    #[test]
    fn pressure_hull_reads_and_builds() {
        let h = MyringHull::paper();
        let s = parse(PRESSURE, &h).unwrap().pressure_hull.unwrap();
        assert_eq!(s.aft_closure, AftClosureKind::Flat(EdgeSupport::Clamped));
        let p = s.build(&h);
        assert!((p.tube.wall_m - 0.003).abs() < 1e-15);
        match p.aft {
            AftClosure::Bulkhead(EndCap::FlatPlate { radius_m, .. }) => {
                assert!((radius_m - (0.08414 - 0.003)).abs() < 1e-12)
            }
            other => panic!("{other:?}"),
        }
        let e = error(&PRESSURE.replace("ovality = 0.005", "ovality = 0.5"));
        assert!(
            e.starts_with("`pressure_hull.ovality` = 0.5 is out of range: allowed [0, 0.05]"),
            "{e}"
        );
        let e = error(&PRESSURE.replace(
            "material = \"al6061-t6\"",
            "material = \"al6061-t6\"\npoisson = 0.3",
        ));
        assert!(
            e.contains("`pressure_hull.material`: give `material`"),
            "{e}"
        );
        let e = error(&PRESSURE.replace(
            "aft_closure = \"flat-clamped\"",
            "aft_closure = \"hemisphere\"",
        ));
        assert!(e.contains("`hemisphere` is not allowed: \"tail\""), "{e}");
        let e = error(&PRESSURE.replace("wall_mm = 3.0", "wall_mm = 50.0"));
        assert!(
            e.starts_with("`pressure_hull.wall_mm` = 50 is out of range"),
            "{e}"
        );
    }

    #[test]
    fn default_choices_are_the_documented_ones() {
        let h = MyringHull::paper();
        let d = PressureHullSpec::default_choices(&h);
        assert!((d.wall_m - 0.0027686).abs() < 1e-9);
        assert!((d.unsupported_length_m - 0.75).abs() < 1e-12);
        assert_eq!(
            (d.nose_cap, d.aft_closure),
            (NoseCapKind::Hemisphere, AftClosureKind::Tail)
        );
    }
}
