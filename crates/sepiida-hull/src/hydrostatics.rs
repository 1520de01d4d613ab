//! Hydrostatics: the hull's displaced mass against the vehicle's mass, and the bladder volume
//! that makes the vehicle neutral (docs/model.md §2: m0 = m_total − ρ(V_hull + V_b)).

/// The buoyancy balance of a vehicle on a hull.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuoyancyBalance {
    /// ρ V_hull (kg).
    pub displaced_mass_kg: f64,
    /// m_total (kg).
    pub vehicle_mass_kg: f64,
    /// Net heaviness with an empty bladder, m_total − ρ V_hull (kg; positive sinks).
    pub net_heaviness_empty_kg: f64,
    /// Bladder volume for neutral buoyancy, m_total/ρ − V_hull (m³); negative when the hull
    /// alone already displaces more than the vehicle weighs.
    pub neutral_bladder_m3: f64,
    /// Bladder capacity (m³).
    pub bladder_capacity_m3: f64,
}

impl BuoyancyBalance {
    /// The balance of a vehicle of mass `vehicle_mass_kg` on a hull of `hull_volume_m3`, with
    /// a bladder of `bladder_capacity_m3`, in water of density `rho`.
    pub fn new(
        hull_volume_m3: f64,
        vehicle_mass_kg: f64,
        bladder_capacity_m3: f64,
        rho: f64,
    ) -> Self {
        Self {
            displaced_mass_kg: rho * hull_volume_m3,
            vehicle_mass_kg,
            net_heaviness_empty_kg: vehicle_mass_kg - rho * hull_volume_m3,
            neutral_bladder_m3: vehicle_mass_kg / rho - hull_volume_m3,
            bladder_capacity_m3,
        }
    }

    /// Whether the bladder's range [0, capacity] contains the neutral volume.
    pub fn bladder_covers_neutral(&self) -> bool {
        (0.0..=self.bladder_capacity_m3).contains(&self.neutral_bladder_m3)
    }

    /// Mass to add (positive) or remove (negative) so that neutral falls at half the bladder,
    /// the default trim of docs/model.md §4 (kg).
    pub fn ballast_for_half_bladder_kg(&self, rho: f64) -> f64 {
        rho * (0.5 * self.bladder_capacity_m3 - self.neutral_bladder_m3)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vehicle_weighing_its_hull_plus_half_the_bladder_is_covered() {
        let b = BuoyancyBalance::new(0.010, 10.5, 0.001, 1000.0);
        assert!((b.neutral_bladder_m3 - 0.0005).abs() < 1e-15);
        assert!(b.bladder_covers_neutral());
        assert!(b.ballast_for_half_bladder_kg(1000.0).abs() < 1e-9);
    }

    #[test]
    fn a_hull_too_big_for_its_mass_is_not_covered() {
        let b = BuoyancyBalance::new(0.020, 10.85, 0.001, 1000.0);
        assert!((b.net_heaviness_empty_kg + 9.15).abs() < 1e-9);
        assert!(!b.bladder_covers_neutral());
        assert!((b.ballast_for_half_bladder_kg(1000.0) - 9.65).abs() < 1e-9);
    }
}
