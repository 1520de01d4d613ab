//! The paper's published numbers (Garcia Rangel et al., Robotica 39(5), 2021), for the
//! side-by-side report. Values as printed; docs/model.md §6 says where the print is
//! inconsistent.

/// One published value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Published {
    /// Symbol as the paper writes it.
    pub symbol: &'static str,
    /// The value.
    pub value: f64,
    /// Unit.
    pub unit: &'static str,
}

const fn p(symbol: &'static str, value: f64, unit: &'static str) -> Published {
    Published {
        symbol,
        value,
        unit,
    }
}

/// Table III, "Myring" column (strip theory / Blevins), where the paper gives one.
pub const TABLE_III_MYRING: [Published; 4] = [
    p("Y_v̇", -57.2693, "kg"),
    p("Z_ẇ", -20.3778, "kg"),
    p("M_q̇", -14.2225, "kg·m²"),
    p("N_ṙ", -6.4439, "kg·m²"),
];

/// Table III, "CFD estimate" column.
pub const TABLE_III_CFD: [Published; 6] = [
    p("X_u̇", -0.7739, "kg"),
    p("Y_v̇", -58.9255, "kg"),
    p("Z_ẇ", -22.034, "kg"),
    p("K_ṗ", -0.8065, "kg·m²"),
    p("M_q̇", -15.5673, "kg·m²"),
    p("N_ṙ", -7.7887, "kg·m²"),
];

/// Table II, the longitudinal coefficients the model uses.
pub const TABLE_II: [Published; 7] = [
    p("K_D0", 4.4214, "kg/m"),
    p("K_D", -3.7514, "kg/m/rad²"),
    p("K_L0", -0.3123, "kg/m"),
    p("K_α", 107.891, "kg/m/rad"),
    p("K_M0", 0.1859, "kg"),
    p("K_M", -42.4821, "kg/rad"),
    p("K_q", -108.02, "kg·s/rad"),
];

/// §4.1: safety factors at 100 m, body and tail (FEA, wall thickness not given).
pub const SAFETY_FACTOR_BODY_100M: f64 = 9.56;
/// §4.1, tail.
pub const SAFETY_FACTOR_TAIL_100M: f64 = 8.16;

/// §4: "90 centimeters long" (m).
pub const STATED_LENGTH_M: f64 = 0.90;
/// §4: "the main diameter of the hull is 6 inches" (m).
pub const STATED_DIAMETER_M: f64 = 0.1524;
/// Outside diameter of 6-inch nominal pipe (NPS 6: 6.625 in) (m).
pub const NPS6_OUTSIDE_DIAMETER_M: f64 = 6.625 * 0.0254;
/// Wall of 6-inch schedule 5 pipe, 0.109 in (m): the thinnest standard wall at that diameter.
pub const NPS6_SCHEDULE5_WALL_M: f64 = 0.109 * 0.0254;
