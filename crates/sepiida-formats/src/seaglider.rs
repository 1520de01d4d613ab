//! Seaglider basestation per-dive files (`pSSSDDDD.nc`, NetCDF-4 on HDF5), read with the
//! pure-Rust `netcdf-reader` crate (no libnetcdf or libhdf5; see docs/decisions.md).
//!
//! A dive file holds several time axes: the engineering samples (`time`, `eng_pitchAng` deg,
//! `eng_vbdCC` cc, `eng_elaps_t` s since the dive start, …) on `sg_data_point`, the CTD and the
//! basestation's derived series (`ctd_time`, `ctd_pressure` dbar, `ctd_depth` m,
//! `temperature`, `conductivity`, `salinity`, `density`, `speed_gsm`, `vert_speed_gsm`,
//! `vert_speed`, `glide_angle`, … cm/s and degrees) on `ctd_data_point`, and scalars such as
//! the basestation's flight-model values `sg_cal_hd_a`, `sg_cal_vbdbias`, … (see
//! [`BasestationFlightModel`]).
//!
//! Values are returned as stored, with the `units` attribute as written; fill values read as
//! NaN. Some basestation units attributes are known to be wrong; [`BasestationFlightModel`]
//! documents the meaning it uses for each value.

use std::path::{Path, PathBuf};

use netcdf_reader::NcFile;

use crate::error::{FormatError, Result};

/// One variable read as f64, with its attributes' units.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Variable name.
    pub name: String,
    /// The `units` attribute (empty where the file has none).
    pub units: String,
    /// Dimension names.
    pub dimensions: Vec<String>,
    /// Values in storage order (fill values as NaN).
    pub values: Vec<f64>,
}

/// One basestation dive file.
pub struct SeagliderDive {
    path: PathBuf,
    file: NcFile,
}

impl std::fmt::Debug for SeagliderDive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SeagliderDive")
            .field("path", &self.path)
            .finish()
    }
}

/// The flight-model values the basestation stored in the dive file (`sg_cal_*`), in SI units.
///
/// The basestation's volume model is
/// `V = (volmax + vbd_cc − vbdbias) · exp(−abs_compress · p_dbar + therm_expan · (T − temp_ref))`
/// with volumes in cc; its hydrodynamic model has lift `hd_a` (1/deg), drag `hd_b`, induced
/// drag `hd_c` (1/deg²) and the speed exponent `hd_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BasestationFlightModel {
    /// `sg_cal_hd_a`: lift coefficient per degree of attack.
    pub hd_a: f64,
    /// `sg_cal_hd_b`: drag coefficient (basestation convention, with the `hd_s` speed power).
    pub hd_b: f64,
    /// `sg_cal_hd_c`: induced drag per degree² of attack.
    pub hd_c: f64,
    /// `sg_cal_hd_s`: exponent of the speed dependence of drag (−0.25 by default).
    pub hd_s: f64,
    /// `sg_cal_vbdbias`, converted to m³ (stored in cc): VBD volume at neutral buoyancy offset.
    pub vbdbias_m3: f64,
    /// `sg_cal_mass`, kg.
    pub mass_kg: f64,
    /// `sg_cal_mass_comp`, kg (compressee mass; 0 without one).
    pub mass_comp_kg: f64,
    /// `sg_cal_volmax`, converted to m³. Stored in cc, although the files label it `m^3`.
    pub volmax_m3: f64,
    /// `sg_cal_rho0`, kg/m³.
    pub rho0_kg_m3: f64,
    /// `sg_cal_abs_compress`, converted to 1/Pa. Stored as a fraction per dbar (labelled
    /// `cc/dbar`).
    pub abs_compress_per_pa: f64,
    /// `sg_cal_therm_expan`, 1/K. Stored as a fraction per °C (labelled `cc/degrees_Celsius`).
    pub therm_expan_per_k: f64,
    /// `sg_cal_temp_ref`, °C.
    pub temp_ref_c: f64,
}

impl SeagliderDive {
    /// Opens a dive file.
    pub fn open(path: impl AsRef<Path>) -> Result<SeagliderDive> {
        let path = path.as_ref().to_path_buf();
        if let Err(source) = std::fs::metadata(&path) {
            return Err(FormatError::Io { path, source });
        }
        let file = NcFile::open(&path).map_err(|e| FormatError::NetCdf {
            path: path.clone(),
            what: "opening the file".into(),
            message: e.to_string(),
        })?;
        Ok(SeagliderDive { path, file })
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Names of all variables in the root group.
    pub fn variable_names(&self) -> Result<Vec<String>> {
        Ok(self
            .file
            .variables()
            .map_err(|e| self.nc_error("listing the variables", e))?
            .iter()
            .map(|v| v.name().to_string())
            .collect())
    }

    fn nc_error(&self, what: &str, e: impl std::fmt::Display) -> FormatError {
        FormatError::NetCdf {
            path: self.path.clone(),
            what: what.into(),
            message: e.to_string(),
        }
    }

    /// Reads a numeric variable as f64 (fill values as NaN) with its units.
    pub fn variable(&self, name: &str) -> Result<Variable> {
        let var = self
            .file
            .variable(name)
            .map_err(|_| FormatError::NoSuchVariable {
                path: self.path.clone(),
                kind: "variable",
                name: name.into(),
                hint: String::new(),
            })?;
        let units = var
            .attribute("units")
            .and_then(|a| a.value.as_string())
            .unwrap_or_default()
            .trim_end_matches('\0')
            .to_string();
        let dimensions = var.dimensions().iter().map(|d| d.name.clone()).collect();
        let values = self
            .file
            .read_variable_masked(name)
            .map_err(|e| self.nc_error(&format!("reading variable `{name}`"), e))?
            .iter()
            .copied()
            .collect();
        Ok(Variable {
            name: name.into(),
            units,
            dimensions,
            values,
        })
    }

    /// Reads a scalar (one-value) variable.
    pub fn scalar(&self, name: &str) -> Result<f64> {
        let v = self.variable(name)?;
        match v.values.as_slice() {
            [x] => Ok(*x),
            other => Err(FormatError::Inconsistent {
                what: format!(
                    "{}: variable `{name}` has {} values, expected one",
                    self.path.display(),
                    other.len()
                ),
            }),
        }
    }

    /// A text attribute of the file (e.g. `platform_id`), if present.
    pub fn global_text(&self, name: &str) -> Option<String> {
        self.file
            .global_attribute(name)
            .ok()
            .and_then(|a| a.value.as_string())
    }

    /// The basestation's flight-model values stored in the file.
    pub fn flight_model(&self) -> Result<BasestationFlightModel> {
        let s = |n: &str| self.scalar(n);
        Ok(BasestationFlightModel {
            hd_a: s("sg_cal_hd_a")?,
            hd_b: s("sg_cal_hd_b")?,
            hd_c: s("sg_cal_hd_c")?,
            hd_s: s("sg_cal_hd_s")?,
            vbdbias_m3: s("sg_cal_vbdbias")? * 1e-6,
            mass_kg: s("sg_cal_mass")?,
            mass_comp_kg: s("sg_cal_mass_comp").unwrap_or(0.0),
            volmax_m3: s("sg_cal_volmax")? * 1e-6,
            rho0_kg_m3: s("sg_cal_rho0")?,
            abs_compress_per_pa: s("sg_cal_abs_compress")? * 1e-4,
            therm_expan_per_k: s("sg_cal_therm_expan")?,
            temp_ref_c: s("sg_cal_temp_ref")?,
        })
    }
}
