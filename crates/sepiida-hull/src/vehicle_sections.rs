//! The vehicle file's hull-design sections, `[[lifting_surface]]` and `[pressure_hull]`, as
//! the hull tool's geometry. The model reads and checks them with the rest of the vehicle
//! file (`sepiida_model::hull_design`), so that every command refuses a bad one alike; here
//! they only become [`LiftingSurface`]s and a [`PressureHullSpec`].
//!
//! A file without `[pressure_hull]` is rated with [`PressureHullSpec::default_choices`],
//! which the report says.

use sepiida_model::hull_design::{
    AftClosureSection, HullDesign, HullMaterial, LiftingSurfaceSection, NoseClosure, PlateEdge,
    PressureHullSection, SurfaceOrientation,
};

use crate::end_cap::{EdgeSupport, EndCap};
use crate::geometry::MyringHull;
use crate::lifting_surface::{LiftingSurface, Orientation};
use crate::pressure_hull::{CollapseInputs, Material, Tube};
use crate::tail_shell::TailShell;
use crate::{AftClosure, PressureHull};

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

impl VehicleSections {
    /// The hull tool's view of the vehicle's checked hull-design tables.
    pub fn of(design: &HullDesign) -> Self {
        Self {
            surfaces: design.surfaces.iter().map(surface).collect(),
            pressure_hull: design.pressure_hull.as_ref().map(PressureHullSpec::of),
        }
    }
}

fn surface(s: &LiftingSurfaceSection) -> LiftingSurface {
    LiftingSurface {
        name: s.name.clone(),
        root_chord_m: s.root_chord_m,
        tip_chord_m: s.tip_chord_m,
        span_m: s.span_m,
        leading_edge_sweep_rad: s.leading_edge_sweep_rad,
        root_leading_edge_m: s.root_leading_edge_m,
        orientation: match s.orientation {
            SurfaceOrientation::Horizontal => Orientation::Horizontal,
            SurfaceOrientation::Vertical => Orientation::Vertical,
            SurfaceOrientation::Roll(phi) => Orientation::Roll(phi),
        },
        thickness_ratio: s.thickness_ratio,
    }
}

fn edge(e: PlateEdge) -> EdgeSupport {
    match e {
        PlateEdge::Clamped => EdgeSupport::Clamped,
        PlateEdge::SimplySupported => EdgeSupport::SimplySupported,
    }
}

/// The material a checked `material` names; a custom one is called `custom_name` in reports.
pub fn material_of(m: &HullMaterial, custom_name: &str) -> Material {
    match *m {
        HullMaterial::Aluminium6061T6 => Material::aluminium_6061_t6(),
        HullMaterial::Custom {
            yield_pa,
            youngs_pa,
            poisson,
        } => Material {
            name: custom_name.into(),
            yield_pa,
            youngs_pa,
            poisson,
        },
    }
}

impl PressureHullSpec {
    /// The file's `[pressure_hull]`, as the model checked it.
    pub fn of(p: &PressureHullSection) -> Self {
        let material = material_of(&p.material, "the file's material");
        Self {
            material,
            wall_m: p.wall_m,
            unsupported_length_m: p.unsupported_length_m,
            collapse: CollapseInputs {
                ovality: p.ovality,
                fabrication_factor: p.fabrication_factor,
            },
            nose_cap: match p.nose_cap {
                NoseClosure::Hemisphere => NoseCapKind::Hemisphere,
                NoseClosure::Flat(e) => NoseCapKind::Flat(edge(e)),
            },
            nose_cap_thickness_m: p.nose_cap_thickness_m,
            aft_closure: match p.aft_closure {
                AftClosureSection::Tail => AftClosureKind::Tail,
                AftClosureSection::Flat(e) => AftClosureKind::Flat(edge(e)),
            },
            aft_thickness_m: p.aft_thickness_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn pressure_hull_builds() {
        let h = MyringHull::paper();
        let design = HullDesign::from_toml_str(PRESSURE, h.length(), h.diameter_m).unwrap();
        let s = VehicleSections::of(&design).pressure_hull.unwrap();
        assert_eq!(s.aft_closure, AftClosureKind::Flat(EdgeSupport::Clamped));
        let p = s.build(&h);
        assert!((p.tube.wall_m - 0.003).abs() < 1e-15);
        match p.aft {
            AftClosure::Bulkhead(EndCap::FlatPlate { radius_m, .. }) => {
                assert!((radius_m - (0.08414 - 0.003)).abs() < 1e-12)
            }
            other => panic!("{other:?}"),
        }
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
