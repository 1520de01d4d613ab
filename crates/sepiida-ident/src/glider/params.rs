//! The parameters of the glider flight models, their names, units, defaults and bounds.
//!
//! Two families of lift/drag laws are built in (the private `hydro` module): the Slocum form of
//! Merckelbach's `gliderflight` (Cd0, Cd1, ah, aw on a reference area S) and the Seaglider
//! form of the basestation (hd_a, hd_b, hd_c on the hull length squared, α in degrees). The
//! buoyancy parameters are common to both.

use crate::param::Parameter;

/// Which lift/drag law, with its fixed geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Family {
    /// Slocum (gliderflight form): L = q S (ah + aw) α, D = q S (Cd0 + Cd1 α²), α in rad.
    Slocum {
        /// Reference area S, m² (0.1 m² for a Slocum).
        area_m2: f64,
    },
    /// Seaglider (basestation form): L = q l² hd_a α°, D = q l² (hd_b q^hd_s + hd_c α°²),
    /// α° in degrees, q in Pa.
    Seaglider {
        /// Hull length l, m (1.8 m for a Seaglider).
        length_m: f64,
        /// Exponent hd_s of the dynamic pressure in the parasitic drag (−0.25).
        hd_s: f64,
    },
}

impl Family {
    /// The Slocum G1/G2 geometry of gliderflight: S = 0.1 m².
    pub fn slocum() -> Self {
        Family::Slocum { area_m2: 0.1 }
    }

    /// The Seaglider geometry of the basestation: l = 1.8 m, hd_s = −0.25.
    pub fn seaglider() -> Self {
        Family::Seaglider {
            length_m: 1.8,
            hd_s: -0.25,
        }
    }

    /// The name, for tables.
    pub fn name(&self) -> &'static str {
        match self {
            Family::Slocum { .. } => "Slocum (gliderflight lift/drag form)",
            Family::Seaglider { .. } => "Seaglider (basestation lift/drag form)",
        }
    }

    /// The parameters of this family's models, in the order of the parameter vector.
    pub fn parameter_ids(&self) -> &'static [ParamId] {
        match self {
            Family::Slocum { .. } => &SLOCUM,
            Family::Seaglider { .. } => &SEAGLIDER,
        }
    }
}

const SLOCUM: [ParamId; 10] = [
    ParamId::VolumeM3,
    ParamId::MassKg,
    ParamId::Cd0,
    ParamId::Cd1,
    ParamId::Ah,
    ParamId::Aw,
    ParamId::CompressPerPa,
    ParamId::ExpanPerK,
    ParamId::AirVolumeM3,
    ParamId::DragDriftPerDay,
];

const SEAGLIDER: [ParamId; 9] = [
    ParamId::VolumeM3,
    ParamId::MassKg,
    ParamId::HdA,
    ParamId::HdB,
    ParamId::HdC,
    ParamId::CompressPerPa,
    ParamId::ExpanPerK,
    ParamId::AirVolumeM3,
    ParamId::DragDriftPerDay,
];

/// A glider model parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamId {
    /// Displaced volume V0 at zero sea pressure, the reference temperature and zero buoyancy
    /// change, m³.
    VolumeM3,
    /// Vehicle mass, kg.
    MassKg,
    /// Parasitic drag coefficient Cd0 (Slocum).
    Cd0,
    /// Induced drag coefficient Cd1, per rad² (Slocum).
    Cd1,
    /// Lift slope of the hull ah, per rad (Slocum).
    Ah,
    /// Lift slope of the wings aw, per rad (Slocum).
    Aw,
    /// Lift coefficient hd_a, per degree (Seaglider).
    HdA,
    /// Parasitic drag coefficient hd_b, Pa^(−hd_s) (Seaglider).
    HdB,
    /// Induced drag coefficient hd_c, per degree² (Seaglider).
    HdC,
    /// Hull compressibility ε, per Pa: V = (V0 + ΔV)·exp(−ε p + …).
    CompressPerPa,
    /// Thermal expansion coefficient, per K: V = (V0 + ΔV)·exp(… + a (T − T_ref)).
    ExpanPerK,
    /// Volume of free air carried at the surface (in the air bladder, fairing and wet spaces),
    /// m³, compressed isothermally with depth: V_air = V_air0 · p_atm / (p_atm + p).
    AirVolumeM3,
    /// Relative drift of the parasitic drag, per day (biofouling): drag × (1 + r (t − t0)).
    DragDriftPerDay,
}

impl ParamId {
    /// Every parameter, for error messages.
    pub const ALL: [ParamId; 13] = [
        ParamId::VolumeM3,
        ParamId::MassKg,
        ParamId::Cd0,
        ParamId::Cd1,
        ParamId::Ah,
        ParamId::Aw,
        ParamId::HdA,
        ParamId::HdB,
        ParamId::HdC,
        ParamId::CompressPerPa,
        ParamId::ExpanPerK,
        ParamId::AirVolumeM3,
        ParamId::DragDriftPerDay,
    ];

    /// The canonical name (with its unit where it has one).
    pub fn name(self) -> &'static str {
        match self {
            ParamId::VolumeM3 => "volume_m3",
            ParamId::MassKg => "mass_kg",
            ParamId::Cd0 => "cd0",
            ParamId::Cd1 => "cd1",
            ParamId::Ah => "ah",
            ParamId::Aw => "aw",
            ParamId::HdA => "hd_a",
            ParamId::HdB => "hd_b",
            ParamId::HdC => "hd_c",
            ParamId::CompressPerPa => "compress_per_pa",
            ParamId::ExpanPerK => "expan_per_k",
            ParamId::AirVolumeM3 => "air_volume_m3",
            ParamId::DragDriftPerDay => "drag_drift_per_day",
        }
    }

    /// Short names accepted as well (`mass` for `mass_kg`, …).
    pub fn aliases(self) -> &'static [&'static str] {
        match self {
            ParamId::VolumeM3 => &["volume", "vg", "vol0"],
            ParamId::MassKg => &["mass", "mg"],
            ParamId::CompressPerPa => &["compress", "compressibility", "epsilon"],
            ParamId::ExpanPerK => &["expan", "thermal_expansion"],
            ParamId::AirVolumeM3 => &["air", "air_volume"],
            ParamId::DragDriftPerDay => &["drag_drift", "biofouling"],
            _ => &[],
        }
    }

    /// The unit, for tables.
    pub fn unit(self) -> &'static str {
        match self {
            ParamId::VolumeM3 => "m³",
            ParamId::MassKg => "kg",
            ParamId::Cd0 => "-",
            ParamId::Cd1 => "1/rad²",
            ParamId::Ah | ParamId::Aw => "1/rad",
            ParamId::HdA => "1/deg",
            ParamId::HdB => "Pa^(-hd_s)",
            ParamId::HdC => "1/deg²",
            ParamId::CompressPerPa => "1/Pa",
            ParamId::ExpanPerK => "1/K",
            ParamId::AirVolumeM3 => "m³",
            ParamId::DragDriftPerDay => "1/day",
        }
    }

    /// The parameter with this name or alias (case-insensitive).
    pub fn parse(name: &str) -> Option<ParamId> {
        let n = name.trim().to_ascii_lowercase();
        ParamId::ALL
            .into_iter()
            .find(|p| p.name() == n || p.aliases().contains(&n.as_str()))
    }

    /// Default start (or fixed) value, typical size, bounds and whether it is free by default.
    fn default_spec(self) -> (f64, f64, f64, f64, bool) {
        // (value, scale, lower, upper, free)
        match self {
            // Start values of volume and mass are replaced from the data (see
            // `default_parameters`); the bounds are wide physical limits for a glider.
            ParamId::VolumeM3 => (0.06, 0.01, 1e-3, 1.0, false),
            ParamId::MassKg => (60.0, 1.0, 1.0, 1000.0, true),
            ParamId::Cd0 => (0.15, 0.1, 1e-3, 5.0, true),
            ParamId::Cd1 => (10.5, 1.0, 0.0, 200.0, false),
            ParamId::Ah => (3.8, 1.0, 0.0, 50.0, false),
            ParamId::Aw => (
                wing_lift_slope(7.0, 43f64.to_radians()),
                1.0,
                0.0,
                50.0,
                false,
            ),
            // Basestation defaults (Seaglider): a = 0.003836 /deg, b = 0.010078, c = 9.85e-6 /deg².
            ParamId::HdA => (0.003836, 1e-3, 1e-5, 0.1, true),
            ParamId::HdB => (0.010078, 1e-3, 1e-5, 1.0, true),
            ParamId::HdC => (9.85e-6, 1e-6, 0.0, 1e-3, false),
            ParamId::CompressPerPa => (5e-10, 1e-10, 0.0, 1e-8, false),
            ParamId::ExpanPerK => (0.0, 1e-5, -1e-3, 1e-3, false),
            ParamId::AirVolumeM3 => (0.0, 1e-4, 0.0, 0.01, false),
            ParamId::DragDriftPerDay => (0.0, 0.01, -10.0, 10.0, false),
        }
    }

    /// This parameter with its default numbers.
    pub fn default_parameter(self) -> Parameter {
        let (value, scale, lower, upper, free) = self.default_spec();
        Parameter {
            name: self.name().to_string(),
            value,
            free,
            lower,
            upper,
            scale,
        }
    }
}

/// Lift slope (per rad) of a swept wing of aspect ratio `aspect` and sweep `sweep_rad`,
/// from the lifting-line estimate 2πA / (2 + √(A²(1 + tan²Λ) + 4)) that gliderflight uses
/// for the Slocum wing (A = 7, Λ = 43°: 3.73 per rad).
pub fn wing_lift_slope(aspect: f64, sweep_rad: f64) -> f64 {
    let t = sweep_rad.tan();
    std::f64::consts::TAU * aspect / (2.0 + (aspect * aspect * (1.0 + t * t) + 4.0).sqrt())
}

/// The default parameter list of a family, in its order: Slocum fits mass and Cd0 with the
/// volume fixed (gliderflight's workflow); Seaglider fits mass, hd_a and hd_b.
pub fn default_parameters(family: &Family) -> Vec<Parameter> {
    family
        .parameter_ids()
        .iter()
        .map(|p| p.default_parameter())
        .collect()
}
