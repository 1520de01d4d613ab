//! Seawater from a CTD: practical salinity from conductivity (PSS-78) and in-situ density
//! (TEOS-10).
//!
//! - Practical salinity: PSS-78 through the `gsw` crate (a Rust port of the TEOS-10 GSW
//!   toolbox), which takes conductivity in mS/cm and ITS-90 temperature.
//! - Density: TEOS-10 with the 75-term polynomial for specific volume (`gsw::volume::rho`,
//!   in terms of Absolute Salinity and Conservative Temperature). The `gsw` crate has no
//!   `CT_from_t`, so [`conservative_temperature`] inverts the identity
//!   `h_CT(SA, CT, p) = cp0 · (T0 + t) / (T0 + θ)` (θ potential temperature, `CT = CT(SA, θ)`),
//!   with the 75-term enthalpy derivative, by Newton iteration.
//! - Absolute Salinity is taken as Reference Salinity, `SA ≈ SR = SP · 35.16504/35`, i.e. the
//!   composition anomaly δSA of the SAAR atlas is set to zero (the atlas is not in the crate,
//!   and it does not describe coastal waters anyway). In the open ocean δSA is 0 to 0.025 g/kg
//!   (largest in the deep North Pacific, under 0.01 g/kg in most surface waters); with
//!   ∂ρ/∂SA ≈ 0.78 kg/m³ per g/kg the implied density error is below 0.02 kg/m³, and below
//!   0.01 kg/m³ at the surface — 1e-5 of the density, far below what a flight-model fit
//!   resolves (a 60 kg glider's buoyancy moves by 0.6 g per 0.01 kg/m³).
//!
//! Check values from the TEOS-10 documentation and PSS-78's definition are in the tests.

use gsw::conversions::{ct_from_pt, sr_from_sp};
use gsw::volume::{enthalpy_first_derivatives, rho};

/// Celsius zero in kelvin.
const T0_K: f64 = 273.15;
/// TEOS-10's cp0, the heat capacity that defines Conservative Temperature (J kg⁻¹ K⁻¹).
const CP0: f64 = 3_991.867_957_119_63;

/// Practical salinity (PSS-78) from conductivity in S/m, in-situ temperature in °C (ITS-90)
/// and sea pressure in dbar. NaN where the inputs are outside PSS-78's domain or not finite.
pub fn practical_salinity(conductivity_s_m: f64, temperature_c: f64, pressure_dbar: f64) -> f64 {
    if !(conductivity_s_m.is_finite() && temperature_c.is_finite() && pressure_dbar.is_finite()) {
        return f64::NAN;
    }
    // gsw takes mS/cm: 1 S/m = 10 mS/cm.
    gsw::practical_salinity::sp_from_c(10.0 * conductivity_s_m, temperature_c, pressure_dbar)
        .unwrap_or(f64::NAN)
}

/// Reference Salinity (g/kg), the TEOS-10 Absolute Salinity of seawater of reference
/// composition: `SP · 35.16504/35`.
pub fn reference_salinity(practical_salinity: f64) -> f64 {
    sr_from_sp(practical_salinity)
}

/// Conservative Temperature (°C) from Absolute Salinity (g/kg), in-situ temperature (°C) and
/// sea pressure (dbar), with the 75-term enthalpy (see the module notes). NaN if the inputs
/// are out of range or the iteration does not converge.
pub fn conservative_temperature(
    absolute_salinity: f64,
    temperature_c: f64,
    pressure_dbar: f64,
) -> f64 {
    let (sa, t, p) = (absolute_salinity, temperature_c, pressure_dbar);
    if !(sa.is_finite() && t.is_finite() && p.is_finite()) {
        return f64::NAN;
    }
    // θ starts at t; t(θ) = (T0 + θ)·h_CT(SA, CT(θ), p)/cp0 − T0 has slope ≈ 1 in θ.
    let mut theta = t;
    for _ in 0..20 {
        let Ok(ct) = ct_from_pt(sa, theta) else {
            return f64::NAN;
        };
        let Ok((_, h_ct)) = enthalpy_first_derivatives(sa, ct, p) else {
            return f64::NAN;
        };
        let t_model = (T0_K + theta) * h_ct / CP0 - T0_K;
        let step = (t - t_model) * CP0 / h_ct;
        theta += step;
        if step.abs() < 1e-12 {
            return ct_from_pt(sa, theta).unwrap_or(f64::NAN);
        }
    }
    f64::NAN
}

/// In-situ density (kg/m³) from Absolute Salinity (g/kg), in-situ temperature (°C) and sea
/// pressure (dbar), TEOS-10 75-term.
pub fn density_from_absolute_salinity(
    absolute_salinity: f64,
    temperature_c: f64,
    pressure_dbar: f64,
) -> f64 {
    let ct = conservative_temperature(absolute_salinity, temperature_c, pressure_dbar);
    if ct.is_nan() {
        return f64::NAN;
    }
    rho(absolute_salinity, ct, pressure_dbar).unwrap_or(f64::NAN)
}

/// In-situ density (kg/m³) from practical salinity, in-situ temperature (°C) and sea pressure
/// (dbar), taking Absolute Salinity as Reference Salinity (δSA = 0, see the module notes).
pub fn density(practical_salinity: f64, temperature_c: f64, pressure_dbar: f64) -> f64 {
    if !practical_salinity.is_finite() || practical_salinity < 0.0 {
        return f64::NAN;
    }
    density_from_absolute_salinity(
        reference_salinity(practical_salinity),
        temperature_c,
        pressure_dbar,
    )
}

#[cfg(test)]
// The check values are written as the TEOS-10 documentation prints them.
#[allow(clippy::excessive_precision, clippy::unreadable_literal)]
mod tests {
    use super::*;

    // The TEOS-10 toolbox's documented example cast (GSW check data, used in the docs of
    // gsw_CT_from_t, gsw_rho, gsw_rho_t_exact and gsw_SP_from_C).
    const SA: [f64; 6] = [34.7118, 34.8915, 35.0256, 34.8472, 34.7366, 34.7324];
    const T: [f64; 6] = [28.7856, 28.4329, 22.8103, 10.2600, 6.8863, 4.4036];
    const P: [f64; 6] = [10.0, 50.0, 125.0, 250.0, 600.0, 1000.0];

    #[test]
    fn pss78_definition_and_unesco_check_value() {
        // By definition SP = 35 at R = 1, t68 = 15 °C, p = 0; C(35, 15, 0) = 42.914 mS/cm.
        let t90_15 = 15.0 / 1.00024;
        assert!((practical_salinity(4.2914, t90_15, 0.0) - 35.0).abs() < 1e-4);
        // UNESCO (1983) check value: R = 1.888091, t68 = 40 °C, p = 10000 dbar → SP = 40.0000.
        let sp = practical_salinity(1.888_091 * 4.2914, 40.0 / 1.00024, 10_000.0);
        assert!((sp - 40.0).abs() < 1e-5, "{sp}");
    }

    #[test]
    fn pss78_gsw_example() {
        let c_ms_cm = [34.5487, 34.7275, 34.8605, 34.6810, 34.5680, 34.5600];
        let sp_ref = [
            20.009869599086951,
            20.265511864874270,
            22.981513062527689,
            31.204503263727982,
            34.032315787432829,
            36.400308494388170,
        ];
        for i in 0..6 {
            let sp = practical_salinity(c_ms_cm[i] / 10.0, T[i], P[i]);
            assert!((sp - sp_ref[i]).abs() < 1e-6, "{i}: {sp} vs {}", sp_ref[i]);
        }
    }

    #[test]
    fn conservative_temperature_gsw_example() {
        let ct_ref = [
            28.809854569021972,
            28.439229647630515,
            22.786260133041858,
            10.226095002709197,
            6.827240185758281,
            4.323691908895710,
        ];
        for i in 0..6 {
            let ct = conservative_temperature(SA[i], T[i], P[i]);
            assert!((ct - ct_ref[i]).abs() < 2e-4, "{i}: {ct} vs {}", ct_ref[i]);
        }
    }

    #[test]
    fn density_gsw_example() {
        // gsw_rho_t_exact(SA, t, p) from the full Gibbs function; the 75-term polynomial is
        // good to ~1e-3 kg/m³ in the oceanographic range (measured here: within 5.2e-4).
        let rho_ref = [
            1021.840173185531,
            1022.262689926782,
            1024.427715941676,
            1027.790201811623,
            1029.837714725961,
            1032.002404116447,
        ];
        for i in 0..6 {
            let r = density_from_absolute_salinity(SA[i], T[i], P[i]);
            assert!((r - rho_ref[i]).abs() < 1e-3, "{i}: {r} vs {}", rho_ref[i]);
        }
    }

    #[test]
    fn bad_inputs_give_nan() {
        assert!(density(f64::NAN, 10.0, 0.0).is_nan());
        assert!(density(-1.0, 10.0, 0.0).is_nan());
        assert!(practical_salinity(3.0, f64::INFINITY, 0.0).is_nan());
    }
}
