//! The whole hull analysis behind `sepiida hull`: one hull with its lifting surfaces and
//! pressure hull in, every number of the report out (hydrostatics, added mass, drag and
//! lift, the depth rating, and the walls the paper's safety factors need).
//!
//! The vehicle enters as the few numbers the analysis needs ([`Water`], the mass and the
//! bladder), so that this crate keeps out of the vehicle file's model.

use thiserror::Error;

use crate::drag_lift::{self, EstimateSettings};
use crate::paper;
use crate::pressure_hull::{CollapseInputs, wall_for_safety_factor, water_pressure};
use crate::vehicle_sections::PressureHullSpec;
use crate::{
    AddedMass, AddedMassBreakdown, BodyProperties, BuoyancyBalance, Collapse, DepthRating,
    DragLiftEstimate, FitError, HullError, LambFactors, LiftingSurface, MyringHull, PressureHull,
    TailShell, Tube, TubeCheck,
};

/// What the analysis is asked for.
#[derive(Debug, Clone, Copy)]
pub struct Inputs<'a> {
    /// The Myring profile.
    pub hull: &'a MyringHull,
    /// Fins and wings; empty for a bare hull.
    pub surfaces: &'a [LiftingSurface],
    /// The pressure hull's walls, material and collapse inputs.
    pub pressure: &'a PressureHullSpec,
    /// Depth of the pressure-hull check (m).
    pub depth_m: f64,
    /// Speed at which the Reynolds number and K_q are evaluated (m/s).
    pub reference_speed_m_s: f64,
    /// The water the vehicle floats in.
    pub water: Water,
    /// The vehicle's total mass (kg), for the buoyancy balance.
    pub vehicle_mass_kg: f64,
    /// The ballast bladder's capacity (m³).
    pub bladder_capacity_m3: f64,
}

/// Density and gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Water {
    /// Water density (kg/m³).
    pub density_kg_m3: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity_m_s2: f64,
}

/// Everything the analysis computes.
#[derive(Debug, Clone)]
pub struct HullAnalysis {
    /// Volume, centre of buoyancy, areas.
    pub props: BodyProperties,
    /// Displaced mass against the vehicle's, and the bladder for neutral.
    pub balance: BuoyancyBalance,
    /// Lamb's factors of the equivalent prolate spheroid.
    pub lamb: LambFactors,
    /// Added mass about the centre of buoyancy, by contribution.
    pub added: AddedMassBreakdown,
    /// The bare hull's added mass about the nose tip (the paper's reference point).
    pub added_about_nose: AddedMass,
    /// Drag, lift and moment coefficients.
    pub estimate: DragLiftEstimate,
    /// The pressure hull built from the spec.
    pub pressure: PressureHull,
    /// The depth each part allows, and the limiting one.
    pub rating: DepthRating,
    /// The body tube's safety factors at the asked depth.
    pub check: TubeCheck,
    /// The body tube's collapse with ovality.
    pub collapse: Collapse,
    /// Walls giving the paper's 9.56 at 100 m by thin hoop, von Mises, perfect buckling and
    /// collapse with ovality.
    pub walls_for_body: [Option<f64>; 4],
    /// The tail wall giving the paper's 8.16 at 100 m by our tail membrane analysis.
    pub tail_wall_for_tail: Option<f64>,
    /// The tail membrane's largest von Mises stress and the body's thin-wall one, over p,
    /// for the same wall as the body.
    pub tail_and_body_stress_per_pa: (f64, f64),
}

/// Why the analysis could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// The drag and lift estimate's fit failed.
    #[error(transparent)]
    Estimate(#[from] FitError),
    /// The body tube built from the pressure-hull spec is not a tube (its wall or
    /// unsupported length is out of range).
    #[error(transparent)]
    Tube(HullError),
}

/// The whole analysis of one hull.
pub fn analyse(i: &Inputs) -> Result<HullAnalysis, AnalysisError> {
    let rho = i.water.density_kg_m3;
    let g = i.water.gravity_m_s2;
    let body = i.hull.body();
    let props = BodyProperties::of(&body);
    let balance = BuoyancyBalance::new(
        props.volume_m3,
        i.vehicle_mass_kg,
        i.bladder_capacity_m3,
        rho,
    );
    let lamb = LambFactors::prolate(props.length_m / props.max_diameter_m);
    let cb = props.centre_of_buoyancy_m;
    let added = AddedMass::breakdown(&body, i.surfaces, cb, rho);
    let added_about_nose = AddedMass::bare_hull(&body, 0.0, rho);
    let settings = EstimateSettings {
        rho,
        reference_speed_m_s: i.reference_speed_m_s,
        ..EstimateSettings::default()
    };
    let estimate = drag_lift::estimate(&body, i.surfaces, cb, &settings)?;
    let pressure = i.pressure.build(i.hull);
    pressure.tube.validate().map_err(AnalysisError::Tube)?;
    let rating = DepthRating::of(&pressure);
    let m = &pressure.material;
    let check = pressure.tube.check(m, i.depth_m, rho, g);
    let collapse = pressure.tube.collapse(m, &pressure.collapse);
    let (r, l) = (
        pressure.tube.outer_radius_m,
        pressure.tube.unsupported_length_m,
    );
    let at_100 = |t: &Tube| t.check(m, 100.0, rho, g);
    let p100 = water_pressure(100.0, rho, g);
    let body_sf = paper::SAFETY_FACTOR_BODY_100M;
    let inputs: CollapseInputs = pressure.collapse;
    let walls_for_body = [
        wall_for_safety_factor(r, l, body_sf, |t| at_100(t).safety_thin_hoop),
        wall_for_safety_factor(r, l, body_sf, |t| at_100(t).safety_von_mises),
        wall_for_safety_factor(r, l, body_sf, |t| at_100(t).safety_buckling),
        wall_for_safety_factor(r, l, body_sf, |t| t.collapse(m, &inputs).collapse_pa / p100),
    ];
    let tail_at = |wall: f64| TailShell::of(i.hull, wall);
    let tail_wall_for_tail = wall_for_safety_factor(r, l, paper::SAFETY_FACTOR_TAIL_100M, |t| {
        tail_at(t.wall_m).yield_pressure(m) / p100
    });
    let wall = pressure.tube.wall_m;
    let tail_and_body_stress_per_pa = (
        tail_at(wall).membrane().von_mises_per_pa,
        // The body's thin-wall von Mises, (√3/2) pR/t: membrane against membrane.
        0.5 * 3f64.sqrt() * pressure.tube.thin_hoop_stress(1.0),
    );
    Ok(HullAnalysis {
        props,
        balance,
        lamb,
        added,
        added_about_nose,
        estimate,
        pressure,
        rating,
        check,
        collapse,
        walls_for_body,
        tail_wall_for_tail,
        tail_and_body_stress_per_pa,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SEA: Water = Water {
        density_kg_m3: 1025.0,
        gravity_m_s2: 9.81,
    };

    fn analyse_paper(spec: &PressureHullSpec) -> Result<HullAnalysis, AnalysisError> {
        let hull = MyringHull::paper();
        analyse(&Inputs {
            hull: &hull,
            surfaces: &[],
            pressure: spec,
            depth_m: 100.0,
            reference_speed_m_s: 0.3,
            water: SEA,
            vehicle_mass_kg: 11.0,
            bladder_capacity_m3: 1e-3,
        })
    }

    #[test]
    fn each_wall_found_for_the_papers_factor_gives_that_factor_at_100_m() {
        let spec = PressureHullSpec::default_choices(&MyringHull::paper());
        let a = analyse_paper(&spec).unwrap();
        let m = &a.pressure.material;
        let tube = |wall_m: f64| Tube {
            wall_m,
            ..a.pressure.tube
        };
        let check = |w: f64| tube(w).check(m, 100.0, SEA.density_kg_m3, SEA.gravity_m_s2);
        let factors: [&dyn Fn(f64) -> f64; 4] = [
            &|w| check(w).safety_thin_hoop,
            &|w| check(w).safety_von_mises,
            &|w| check(w).safety_buckling,
            &|w| {
                tube(w).collapse(m, &a.pressure.collapse).collapse_pa
                    / water_pressure(100.0, SEA.density_kg_m3, SEA.gravity_m_s2)
            },
        ];
        for (k, (wall, factor)) in a.walls_for_body.iter().zip(factors).enumerate() {
            let wall = wall.unwrap_or_else(|| panic!("wall {k} not found"));
            let sf = factor(wall);
            assert!(
                (sf - paper::SAFETY_FACTOR_BODY_100M).abs() < 1e-6,
                "limit {k}: wall {wall} m gives {sf}"
            );
        }
    }

    #[test]
    fn the_balance_weighs_the_hull_against_the_vehicle_given() {
        let spec = PressureHullSpec::default_choices(&MyringHull::paper());
        let a = analyse_paper(&spec).unwrap();
        let b = &a.balance;
        assert_eq!(b.vehicle_mass_kg, 11.0);
        assert_eq!(b.bladder_capacity_m3, 1e-3);
        let displaced = SEA.density_kg_m3 * a.props.volume_m3;
        assert!((b.displaced_mass_kg - displaced).abs() < 1e-12);
        assert!((b.net_heaviness_empty_kg - (11.0 - displaced)).abs() < 1e-12);
    }

    #[test]
    fn a_wall_as_thick_as_the_radius_is_an_error_not_a_panic() {
        let mut spec = PressureHullSpec::default_choices(&MyringHull::paper());
        spec.wall_m = MyringHull::paper().diameter_m;
        let err = analyse_paper(&spec).unwrap_err();
        assert!(matches!(err, AnalysisError::Tube(_)), "{err:?}");
    }
}
