//! The vehicle file's hull-design tables, `[[lifting_surface]]` (one table per pair of fins
//! or wings) and `[pressure_hull]`: read and checked here, with the rest of the file, so that
//! every command that reads a vehicle refuses the same file with the same message. The
//! dynamics do not use them; `sepiida hull` (sepiida-hull) turns them into its geometry.
//!
//! Both are optional: a file without `[[lifting_surface]]` is a bare hull, one without
//! `[pressure_hull]` is rated with the hull tool's documented defaults. Inside a table every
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

use crate::validate::{End, Invalid, check, positive, quoted, within};
use crate::vehicle::VehicleError;

/// The hull-design tables of a vehicle file, checked, in SI units.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct HullDesign {
    /// The pairs of fins and wings, in file order.
    pub surfaces: Vec<LiftingSurfaceSection>,
    /// The pressure hull, if the file describes it.
    pub pressure_hull: Option<PressureHullSection>,
}

/// How a pair of panels is rolled about the body axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SurfaceOrientation {
    /// Wings in the x–y plane.
    Horizontal,
    /// Fins in the x–z plane.
    Vertical,
    /// Rolled by this angle from the x–y plane (rad).
    Roll(f64),
}

/// One `[[lifting_surface]]` table: a pair of trapezoidal panels.
#[derive(Debug, Clone, PartialEq)]
pub struct LiftingSurfaceSection {
    /// Name for reports.
    pub name: String,
    /// Chord at the hull surface (m).
    pub root_chord_m: f64,
    /// Chord at the tip (m); 0 for a pointed tip.
    pub tip_chord_m: f64,
    /// One panel, from the hull surface to the tip (m).
    pub span_m: f64,
    /// Leading-edge sweep, positive back (rad).
    pub leading_edge_sweep_rad: f64,
    /// Root leading edge, aft of the nose tip (m).
    pub root_leading_edge_m: f64,
    /// How the pair is rolled.
    pub orientation: SurfaceOrientation,
    /// Thickness over chord.
    pub thickness_ratio: f64,
}

/// Edge support of a flat end plate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlateEdge {
    /// Built in all round.
    Clamped,
    /// Free to rotate at the edge.
    SimplySupported,
}

/// The hull material of `[pressure_hull]`.
#[derive(Debug, Clone, PartialEq)]
pub enum HullMaterial {
    /// Aluminium 6061-T6, built in (`material = "al6061-t6"`).
    Aluminium6061T6,
    /// The file's own values.
    Custom {
        /// Yield strength (Pa).
        yield_pa: f64,
        /// Young's modulus (Pa).
        youngs_pa: f64,
        /// Poisson's ratio.
        poisson: f64,
    },
}

/// What closes the nose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoseClosure {
    /// A hemispherical head of the body's diameter.
    Hemisphere,
    /// A flat plate across the bore.
    Flat(PlateEdge),
}

/// What closes the body aft.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AftClosureSection {
    /// The tail shell carries the pressure.
    Tail,
    /// A flat bulkhead across the bore; the tail free-floods.
    Flat(PlateEdge),
}

/// The `[pressure_hull]` table, checked, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureHullSection {
    /// Hull material.
    pub material: HullMaterial,
    /// Wall of the body tube (m).
    pub wall_m: f64,
    /// Length of the tube between the parts that hold it round (m).
    pub unsupported_length_m: f64,
    /// Out-of-roundness f0 = (D_max − D_min)/D.
    pub ovality: f64,
    /// Fabrication factor α_fab.
    pub fabrication_factor: f64,
    /// The nose cap.
    pub nose_cap: NoseClosure,
    /// Its wall or thickness (m).
    pub nose_cap_thickness_m: f64,
    /// The aft closure.
    pub aft_closure: AftClosureSection,
    /// The tail's wall or the bulkhead's thickness (m).
    pub aft_thickness_m: f64,
}

/// The range of an out-of-roundness f0, for the file and for the hull tool's `--ovality`.
pub fn check_ovality(key: &str, f0: f64) -> Result<f64, Invalid> {
    within(key, f0, 0.0, 0.05, "").map_err(|e| e.because("(D_max − D_min)/D, DNV-ST-F101"))
}

/// The range of a fabrication factor α_fab, for the file and for `--fabrication-factor`.
pub fn check_fabrication_factor(key: &str, alpha: f64) -> Result<f64, Invalid> {
    positive(key, alpha, 1.0, "").map_err(|e| e.because("1.00 seamless, 0.93 UO/TRB/ERW, 0.85 UOE"))
}

/// The range of the body tube's wall (mm) on a hull of `diameter_m`, for the file and for
/// `--wall-mm`.
pub fn check_wall_mm(key: &str, wall_mm: f64, diameter_m: f64) -> Result<f64, Invalid> {
    let half_radius_mm = 0.25 * diameter_m / MM;
    within(key, wall_mm, 1e-3, tidy_mm(half_radius_mm), "mm")
        .map_err(|e| e.because("at most half the outer radius"))
}

/// The built-in hull materials' names as a file writes them.
pub const MATERIALS: [&str; 1] = ["al6061-t6"];

/// A built-in material by name (case ignored; `6061-t6` too), or the one-of error.
pub fn material_by_name(key: &str, name: &str) -> Result<HullMaterial, Invalid> {
    match name.to_ascii_lowercase().as_str() {
        "al6061-t6" | "6061-t6" => Ok(HullMaterial::Aluminium6061T6),
        _ => Err(Invalid::one_of(key, name, &MATERIALS)
            .because("or the yield strength, Young's modulus and Poisson's ratio of another")),
    }
}

/// The checked ranges of a custom material, in the file's units (MPa, GPa).
pub fn custom_material(
    keys: [&str; 3],
    yield_mpa: f64,
    youngs_gpa: f64,
    poisson: f64,
) -> Result<HullMaterial, Invalid> {
    Ok(HullMaterial::Custom {
        yield_pa: positive(keys[0], yield_mpa, 10_000.0, "MPa")? * 1e6,
        youngs_pa: positive(keys[1], youngs_gpa, 1_000.0, "GPa")? * 1e9,
        poisson: within(keys[2], poisson, 0.0, 0.499, "")?,
    })
}

/// The thickness ratio of a symmetric NACA four-digit section "NACA 00xx" (case, spaces and
/// '-' ignored).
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

// ---------------------------------------------------------------------------------------
// The tables as written.

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SurfaceEntry {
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
pub(crate) struct PressureEntry {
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

/// Only the hull-design tables of a file; the rest is the vehicle's, checked there.
#[derive(Debug, Deserialize)]
struct DesignOnly {
    #[serde(default)]
    lifting_surface: Vec<SurfaceEntry>,
    pressure_hull: Option<PressureEntry>,
}

const MM: f64 = 1e-3;

impl HullDesign {
    /// Read only `[[lifting_surface]]` and `[pressure_hull]` from `text`, for a Myring hull
    /// `length_m` long (the surfaces must lie on it) of diameter `diameter_m` (which bounds
    /// the walls). [`crate::Vehicle::from_toml_str`] reads them with the rest of the file.
    pub fn from_toml_str(text: &str, length_m: f64, diameter_m: f64) -> Result<Self, VehicleError> {
        let file: DesignOnly = toml::from_str(text).map_err(VehicleError::Parse)?;
        Ok(Self::check(
            file.lifting_surface,
            file.pressure_hull,
            length_m,
            diameter_m,
        )?)
    }

    pub(crate) fn check(
        surfaces: Vec<SurfaceEntry>,
        pressure_hull: Option<PressureEntry>,
        length_m: f64,
        diameter_m: f64,
    ) -> Result<Self, Invalid> {
        let surfaces = surfaces
            .into_iter()
            .enumerate()
            .map(|(i, e)| surface(i, e, length_m))
            .collect::<Result<Vec<_>, _>>()?;
        let pressure_hull = pressure_hull.map(|e| pressure(e, diameter_m)).transpose()?;
        Ok(HullDesign {
            surfaces,
            pressure_hull,
        })
    }
}

/// Which of two ways to give a thing the file chose; neither or both is an [`Invalid`] on
/// the second key.
enum Either<A, B> {
    First(A),
    Second(B),
}

fn one_of<A: std::fmt::Debug, B: std::fmt::Debug>(
    key: impl Fn(&str) -> String,
    a: (&str, Option<A>),
    b: (&str, Option<B>),
) -> Result<Either<A, B>, Invalid> {
    match (a.1, b.1) {
        (Some(x), None) => Ok(Either::First(x)),
        (None, Some(y)) => Ok(Either::Second(y)),
        (Some(_), Some(y)) => Err(Invalid::new(
            key(b.0),
            format!("{y:?}"),
            format!("absent when `{}` is given", a.0),
        )
        .because(format!("give `{}` or `{}`, not both", a.0, b.0))),
        (None, None) => Err(Invalid::new(
            key(a.0),
            "nothing",
            format!("a value, or `{}` instead", b.0),
        )),
    }
}

fn surface(
    i: usize,
    e: SurfaceEntry,
    hull_length_m: f64,
) -> Result<LiftingSurfaceSection, Invalid> {
    use End::Closed;
    let key = |k: &str| format!("lifting_surface[{i}].{k}");
    let root = positive(&key("root_chord_mm"), e.root_chord_mm, 10_000.0, "mm")?;
    let tip = within(&key("tip_chord_mm"), e.tip_chord_mm, 0.0, 10_000.0, "mm")
        .map_err(|e| e.because("0: a pointed tip"))?;
    let span = positive(&key("span_mm"), e.span_mm, 10_000.0, "mm")?;
    let sweep = within(&key("sweep_deg"), e.sweep_deg, -80.0, 80.0, "deg")
        .map_err(|e| e.because("leading edge, positive back"))?;
    let orientation = match one_of(
        key,
        ("orientation", e.orientation),
        ("roll_deg", e.roll_deg),
    )? {
        Either::First(name) => match name.to_ascii_lowercase().as_str() {
            "horizontal" => SurfaceOrientation::Horizontal,
            "vertical" => SurfaceOrientation::Vertical,
            _ => {
                return Err(Invalid::one_of(
                    key("orientation"),
                    &name,
                    &["horizontal", "vertical"],
                )
                .because("or roll_deg, the angle from the x–y plane"));
            }
        },
        Either::Second(deg) => SurfaceOrientation::Roll(
            within(&key("roll_deg"), deg, -90.0, 90.0, "deg")
                .map_err(|e| e.because("from the x–y plane"))?
                .to_radians(),
        ),
    };
    let thickness_ratio = match one_of(
        key,
        ("section", e.section),
        ("thickness_ratio", e.thickness_ratio),
    )? {
        Either::First(name) => naca_thickness_ratio(&name).ok_or_else(|| {
            Invalid::new(
                key("section"),
                quoted(&name),
                "a symmetric NACA section, \"NACA0001\" to \"NACA0040\"",
            )
            .because("give thickness_ratio for another")
        })?,
        Either::Second(t) => within(&key("thickness_ratio"), t, 0.0, 0.4, "")
            .map_err(|e| e.because("thickness over chord"))?,
    };
    let lies_on_hull = |e: Invalid| {
        e.because(format!(
            "the root chord must lie on the hull, {:.1} mm long",
            hull_length_m / MM
        ))
    };
    let last_le_mm = hull_length_m / MM - root;
    let root_leading_edge_mm = match one_of(
        key,
        ("root_leading_edge_mm", e.root_leading_edge_mm),
        ("quarter_chord_mm", e.quarter_chord_mm),
    )? {
        Either::First(le) => check(
            &key("root_leading_edge_mm"),
            le,
            Closed(0.0),
            Closed(tidy_mm(last_le_mm)),
            "mm",
        )
        .map_err(lies_on_hull)?,
        Either::Second(qc) => {
            // The quarter chord of the mean aerodynamic chord lies this far behind the root
            // leading edge (the panel's planform, docs/hull.md §3).
            let taper = tip / root;
            let mean_chord = 2.0 / 3.0 * root * (1.0 + taper + taper * taper) / (1.0 + taper);
            let station = span / 3.0 * (1.0 + 2.0 * taper) / (1.0 + taper);
            let behind = station * sweep.to_radians().tan() + 0.25 * mean_chord;
            check(
                &key("quarter_chord_mm"),
                qc,
                Closed(tidy_up_mm(behind)),
                Closed(tidy_mm(behind + last_le_mm)),
                "mm",
            )
            .map_err(lies_on_hull)?
                - behind
        }
    };
    Ok(LiftingSurfaceSection {
        name: e.name,
        root_chord_m: root * MM,
        tip_chord_m: tip * MM,
        span_m: span * MM,
        leading_edge_sweep_rad: sweep.to_radians(),
        root_leading_edge_m: root_leading_edge_mm * MM,
        orientation,
        thickness_ratio,
    })
}

/// An upper limit derived from other lengths, rounded down to 0.1 mm, so that the message
/// shows a value that passes.
fn tidy_mm(x: f64) -> f64 {
    (x * 10.0).floor() / 10.0
}

/// A lower limit so derived, rounded up to 0.1 mm.
fn tidy_up_mm(x: f64) -> f64 {
    (x * 10.0).ceil() / 10.0
}

fn pressure(e: PressureEntry, diameter_m: f64) -> Result<PressureHullSection, Invalid> {
    let key = |k: &str| format!("pressure_hull.{k}");
    let material = match (e.material, e.yield_mpa, e.youngs_gpa, e.poisson) {
        (Some(name), None, None, None) => material_by_name(&key("material"), &name)?,
        (None, Some(y), Some(e_gpa), Some(nu)) => custom_material(
            [&key("yield_mpa"), &key("youngs_gpa"), &key("poisson")],
            y,
            e_gpa,
            nu,
        )?,
        (name, ..) => {
            return Err(Invalid::new(
                key("material"),
                name.as_deref().map_or("nothing".into(), quoted),
                format!("one of \"{}\"", MATERIALS.join("\", \"")),
            )
            .because(
                "give `material`, or all three of `yield_mpa`, `youngs_gpa` and `poisson`, \
                 not both",
            ));
        }
    };
    let r_mm = 0.5 * diameter_m / MM;
    let wall = check_wall_mm(&key("wall_mm"), e.wall_mm, diameter_m)?;
    let unsupported = positive(
        &key("unsupported_length_mm"),
        e.unsupported_length_mm,
        100_000.0,
        "mm",
    )?;
    let ovality = check_ovality(&key("ovality"), e.ovality)?;
    let fabrication_factor =
        check_fabrication_factor(&key("fabrication_factor"), e.fabrication_factor)?;
    let edge = |name: &str| match name.to_ascii_lowercase().as_str() {
        "flat-clamped" => Some(PlateEdge::Clamped),
        "flat-simply-supported" => Some(PlateEdge::SimplySupported),
        _ => None,
    };
    let nose_cap = match (e.nose_cap.to_ascii_lowercase().as_str(), edge(&e.nose_cap)) {
        ("hemisphere", _) => NoseClosure::Hemisphere,
        (_, Some(s)) => NoseClosure::Flat(s),
        _ => {
            return Err(Invalid::one_of(
                key("nose_cap"),
                &e.nose_cap,
                &["hemisphere", "flat-clamped", "flat-simply-supported"],
            ));
        }
    };
    let aft_closure = match (
        e.aft_closure.to_ascii_lowercase().as_str(),
        edge(&e.aft_closure),
    ) {
        ("tail", _) => AftClosureSection::Tail,
        (_, Some(s)) => AftClosureSection::Flat(s),
        _ => {
            return Err(Invalid::one_of(
                key("aft_closure"),
                &e.aft_closure,
                &["tail", "flat-clamped", "flat-simply-supported"],
            )
            .because("\"tail\": the tail shell carries the pressure"));
        }
    };
    let thickness = |k: &str, v: f64| {
        within(&key(k), v, 1e-3, tidy_mm(r_mm), "mm")
            .map(|t| t * MM)
            .map_err(|e| e.because("at most the outer radius"))
    };
    Ok(PressureHullSection {
        material,
        wall_m: wall * MM,
        unsupported_length_m: unsupported * MM,
        ovality,
        fabrication_factor,
        nose_cap,
        nose_cap_thickness_m: thickness("nose_cap_thickness_mm", e.nose_cap_thickness_mm)?,
        aft_closure,
        aft_thickness_m: thickness("aft_thickness_mm", e.aft_thickness_mm)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const WINGS: &str = r#"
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

    /// The paper hull's Myring length and diameter (m).
    const PAPER: (f64, f64) = (1.06714, 0.16828);

    fn read(text: &str) -> Result<HullDesign, VehicleError> {
        HullDesign::from_toml_str(text, PAPER.0, PAPER.1)
    }

    fn error(text: &str) -> String {
        read(text).unwrap_err().to_string()
    }

    #[test]
    fn two_pairs_read_in_si_units() {
        let s = read(WINGS).unwrap();
        assert_eq!(s.surfaces.len(), 2);
        let w = &s.surfaces[0];
        assert_eq!(w.thickness_ratio, 0.12);
        assert!((w.leading_edge_sweep_rad - 30f64.to_radians()).abs() < 1e-15);
        let f = &s.surfaces[1];
        assert!((f.root_leading_edge_m - 0.9).abs() < 1e-15);
        assert_eq!(f.orientation, SurfaceOrientation::Roll(90f64.to_radians()));
        assert!(s.pressure_hull.is_none());
    }

    #[test]
    fn bad_values_name_the_key_the_value_and_the_range() {
        let e = error(&WINGS.replace("span_mm = 300.0", "span_mm = -3.0"));
        assert_eq!(
            e,
            "`lifting_surface[0].span_mm` = -3 is not allowed: (0, 10000] mm"
        );
        let e = error(&WINGS.replace(
            "root_leading_edge_mm = 900.0",
            "root_leading_edge_mm = 1000.0",
        ));
        assert_eq!(
            e,
            "`lifting_surface[1].root_leading_edge_mm` = 1000 is not allowed: [0, 987.1] mm \
             (the root chord must lie on the hull, 1067.1 mm long)"
        );
        let e = error(&WINGS.replace("section = \"NACA 0012\"", "section = \"NACA2412\""));
        assert_eq!(
            e,
            "`lifting_surface[0].section` = \"NACA2412\" is not allowed: a symmetric NACA \
             section, \"NACA0001\" to \"NACA0040\" (give thickness_ratio for another)"
        );
        let e = error(&WINGS.replace(
            "roll_deg = 90.0",
            "roll_deg = 90.0\norientation = \"vertical\"",
        ));
        assert_eq!(
            e,
            "`lifting_surface[1].roll_deg` = 90.0 is not allowed: absent when `orientation` \
             is given (give `orientation` or `roll_deg`, not both)"
        );
        let e = error(&WINGS.replace("quarter_chord_mm = 450.0\n", ""));
        assert_eq!(
            e,
            "`lifting_surface[0].root_leading_edge_mm` = nothing is not allowed: a value, or \
             `quarter_chord_mm` instead"
        );
        let e = error(&WINGS.replace("sweep_deg = 0.0", "sweep_deg = 0.0\nspan = 3"));
        assert!(e.contains("unknown field `span`"), "{e}");
        let e = error(&WINGS.replace("orientation = \"horizontal\"", "orientation = \"diagonal\""));
        assert_eq!(
            e,
            "`lifting_surface[0].orientation` = \"diagonal\" is not allowed: one of \
             \"horizontal\", \"vertical\" (or roll_deg, the angle from the x–y plane)"
        );
    }

    #[test]
    fn a_quarter_chord_gives_the_root_leading_edge() {
        let w = &read(WINGS).unwrap().surfaces[0];
        // Taper 0.5: mean chord 155.6 mm at 133.3 mm out, the leading edge 77.0 mm back there.
        let behind_mm = 300.0 / 3.0 * 2.0 / 1.5 * 30f64.to_radians().tan()
            + 0.25 * (2.0 / 3.0 * 200.0 * 1.75 / 1.5);
        assert!((w.root_leading_edge_m - (450.0 - behind_mm) * MM).abs() < 1e-12);
        let e = error(&WINGS.replace("quarter_chord_mm = 450.0", "quarter_chord_mm = 20.0"));
        assert!(
            e.starts_with("`lifting_surface[0].quarter_chord_mm` = 20 is not allowed: [115.9, "),
            "{e}"
        );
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
    fn the_pressure_hull_reads_and_refuses_in_the_one_form() {
        let s = read(PRESSURE).unwrap().pressure_hull.unwrap();
        assert_eq!(s.aft_closure, AftClosureSection::Flat(PlateEdge::Clamped));
        assert_eq!(s.material, HullMaterial::Aluminium6061T6);
        assert!((s.wall_m - 0.003).abs() < 1e-15);
        let e = error(&PRESSURE.replace("ovality = 0.005", "ovality = 0.5"));
        assert_eq!(
            e,
            "`pressure_hull.ovality` = 0.5 is not allowed: [0, 0.05] ((D_max − D_min)/D, \
             DNV-ST-F101)"
        );
        let e = error(&PRESSURE.replace(
            "material = \"al6061-t6\"",
            "material = \"al6061-t6\"\npoisson = 0.3",
        ));
        assert!(
            e.starts_with("`pressure_hull.material` = \"al6061-t6\" is not allowed: one of \"al6061-t6\" (give `material`"),
            "{e}"
        );
        let e = error(&PRESSURE.replace("material = \"al6061-t6\"", "material = \"steel\""));
        assert!(
            e.starts_with(
                "`pressure_hull.material` = \"steel\" is not allowed: one of \"al6061-t6\""
            ),
            "{e}"
        );
        let e = error(&PRESSURE.replace(
            "aft_closure = \"flat-clamped\"",
            "aft_closure = \"hemisphere\"",
        ));
        assert!(
            e.starts_with(
                "`pressure_hull.aft_closure` = \"hemisphere\" is not allowed: one of \"tail\", \
                 \"flat-clamped\", \"flat-simply-supported\""
            ),
            "{e}"
        );
        let e = error(&PRESSURE.replace("wall_mm = 3.0", "wall_mm = 50.0"));
        assert_eq!(
            e,
            "`pressure_hull.wall_mm` = 50 is not allowed: [0.001, 42] mm (at most half the \
             outer radius)"
        );
    }
}
