//! `sepiida hull`: the hull design report (geometry and lifting surfaces, hydrostatics, added
//! mass, drag and lift, the pressure hull's depth rating) beside the paper's Tables II and
//! III, the profile plot, and writing the results into a vehicle file; `sepiida hull fit`:
//! coefficients from a CFD sweep.

mod fit;
mod report;
mod views;
mod write;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, anyhow};
use clap::{Args, Subcommand};
use sepiida_hull::vehicle_sections::{PressureHullSpec, VehicleSections, material_of};
use sepiida_hull::{Material, MyringHull};
use sepiida_model::hull_design::{
    check_fabrication_factor, check_ovality, check_wall_mm, custom_material, material_by_name,
};
use sepiida_model::validate::{self, End, Invalid};
use sepiida_model::{HullShape, PAPER_VEHICLE_TOML};

use crate::failure::{Classify, Failure};
use crate::inputs::load_vehicle;
use crate::output::run_out_dir;

/// Arguments of `sepiida hull`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct HullArgs {
    #[command(subcommand)]
    command: Option<HullCommand>,
    /// Vehicle file (TOML) whose [hull] table describes the Myring profile. Without it, the
    /// built-in paper vehicle (vehicles/sepiida.toml).
    vehicle: Option<PathBuf>,
    /// Write the results ([added_mass], and [hydrodynamics] unless --keep-hydrodynamics)
    /// into the vehicle file in place, keeping its comments; each changed value's comment
    /// says "sepiida hull: <method>" and keeps the value it replaced.
    #[arg(long)]
    write: bool,
    /// Write the updated vehicle file here instead of in place.
    #[arg(long, value_name = "FILE", conflicts_with = "write")]
    write_to: Option<PathBuf>,
    /// With --write/--write-to: leave [hydrodynamics] as it is, write only [added_mass].
    #[arg(long)]
    keep_hydrodynamics: bool,
    /// Output folder for report.txt, profile.csv and the profile and planform figures
    /// (PNG/SVG); one holding files of an earlier `hull` is reused, one holding anything else
    /// refused [default: out/hull, or out/hull-2, -3, … when that holds a report: a fresh
    /// folder per run].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write report.txt and profile.csv only, not the PNG/SVG figures.
    #[arg(long)]
    no_plots: bool,
    /// Depth of the pressure-hull check (m): every failure mode's safety factor there, and
    /// whether the hull can go that deep.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 100.0,
        allow_negative_numbers = true
    )]
    depth: f64,
    /// Wall thickness of the body tube (mm) [default: the file's [pressure_hull] wall_mm, or
    /// 2.77, the wall of 6 in schedule 5 pipe, for every wall when the file has none; the
    /// paper does not give it].
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    wall_mm: Option<f64>,
    /// Unsupported length of the tube between the parts that hold it round (mm) [default: the
    /// file's [pressure_hull], or the cylinder between nose and flange, b − b2].
    #[arg(long, value_name = "MM", allow_negative_numbers = true)]
    unsupported_mm: Option<f64>,
    /// Built-in hull material: al6061-t6 (yield 276 MPa, E 68.9 GPa, ν 0.33) [default: the
    /// file's [pressure_hull], or al6061-t6]. Give --yield-mpa, --youngs-gpa and --poisson
    /// together for any other.
    #[arg(long, value_name = "NAME")]
    material: Option<String>,
    /// Yield strength of a custom material (MPa).
    #[arg(long, value_name = "MPA", requires_all = ["youngs_gpa", "poisson"], allow_negative_numbers = true)]
    yield_mpa: Option<f64>,
    /// Young's modulus of a custom material (GPa).
    #[arg(long, value_name = "GPA", requires_all = ["yield_mpa", "poisson"], allow_negative_numbers = true)]
    youngs_gpa: Option<f64>,
    /// Poisson's ratio of a custom material.
    #[arg(long, value_name = "NU", requires_all = ["yield_mpa", "youngs_gpa"], allow_negative_numbers = true)]
    poisson: Option<f64>,
    /// Out-of-roundness f0 = (D_max − D_min)/D of the body tube [default: the file's, or
    /// 0.005, DNV-ST-F101's smallest].
    #[arg(long, value_name = "F0", allow_negative_numbers = true)]
    ovality: Option<f64>,
    /// Fabrication factor α_fab of the tube (1.00 seamless, 0.93 UO/TRB/ERW, 0.85 UOE)
    /// [default: the file's, or 1.00].
    #[arg(long, value_name = "ALPHA", allow_negative_numbers = true)]
    fabrication_factor: Option<f64>,
    /// Speed at which the Reynolds number and K_q are evaluated (m/s).
    #[arg(
        long,
        value_name = "M_S",
        default_value_t = 0.3,
        allow_negative_numbers = true
    )]
    speed: f64,
}

#[derive(Debug, Subcommand)]
enum HullCommand {
    /// Fit K_D0, K_D, K_L0, K_α, K_M0, K_M to a CSV sweep (header
    /// alpha_deg,speed_m_s,drag_n,lift_n,moment_nm at two or more speeds, or
    /// alpha_deg,drag_kg_m,lift_kg_m,moment_kg already divided by V²), with standard errors.
    Fit(FitArgs),
}

#[derive(Debug, Args)]
struct FitArgs {
    /// The sweep (CSV).
    sweep: PathBuf,
    /// Vehicle file whose [hydrodynamics] table receives the fitted coefficients (in place,
    /// comments kept).
    #[arg(long, value_name = "FILE")]
    write: Option<PathBuf>,
}

/// Run `sepiida hull` or `sepiida hull fit`.
pub fn run(args: HullArgs) -> Result<ExitCode, Failure> {
    if let Some(HullCommand::Fit(f)) = &args.command {
        return fit::run(&f.sweep, f.write.as_deref());
    }
    let (vehicle, origin) = load_vehicle(args.vehicle.as_deref())?;
    let source_text = match &args.vehicle {
        Some(p) => fs::read_to_string(p)
            .with_context(|| format!("vehicle file {}: cannot read the file", p.display()))
            .bad_input()?,
        None => PAPER_VEHICLE_TOML.to_string(),
    };
    let hull = myring(&vehicle.hull_shape);
    hull.validate()
        .with_context(|| format!("vehicle file {origin}: [hull]"))
        .bad_input()?;
    let sections = VehicleSections::of(&vehicle.design);
    check_positive("--speed", args.speed, "m/s").bad_input()?;
    check_positive("--depth", args.depth, "m").bad_input()?;
    let pressure_from_file = sections.pressure_hull.is_some();
    let pressure = pressure_spec(&args, sections.pressure_hull, &hull).bad_input()?;
    let request = report::Request {
        hull,
        surfaces: sections.surfaces,
        pressure,
        pressure_from_file,
        depth_m: args.depth,
        reference_speed_m_s: args.speed,
    };
    let result = report::compute(&vehicle, &request).bad_input()?;
    let text = report::render(&vehicle, &origin, &request, &result);
    print!("{text}");

    let out = run_out_dir(
        args.out.as_deref(),
        &Path::new("out").join("hull"),
        report::REPORT,
        &report::OUTPUT_FILES,
    )?;
    report::write_outputs(&out, &request, &text, !args.no_plots).run_failed()?;
    println!("Wrote {}", out.display());

    let target = match (&args.write, &args.write_to) {
        (true, _) => Some(args.vehicle.clone().ok_or_else(|| {
            anyhow!(
                "--write needs a vehicle file to update; use --write-to FILE to write the \
                 built-in paper vehicle with these results"
            )
        })),
        (false, Some(p)) => Some(Ok(p.clone())),
        (false, None) => None,
    };
    if let Some(target) = target {
        let target = target.bad_input()?;
        let updates = write::updates(&result, !args.keep_hydrodynamics);
        write::write_vehicle(&source_text, &updates, &target)?;
        println!(
            "Updated {} ({} values; comments say \"sepiida hull: …\")",
            target.display(),
            updates.len()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// A positive option value, in the one form of every invalid input.
fn check_positive(flag: &str, v: f64, unit: &str) -> Result<f64, Invalid> {
    validate::check(flag, v, End::Open(0.0), End::Open(f64::INFINITY), unit)
}

/// The vehicle file's `[hull]` shape as the hull crate's Myring parameters.
fn myring(s: &HullShape) -> MyringHull {
    MyringHull {
        nose_length_m: s.nose_length_m,
        nose_offset_m: s.nose_offset_m,
        mid_length_m: s.mid_length_m,
        flange_length_m: s.flange_length_m,
        flange_radius_m: s.flange_radius_m,
        tail_length_m: s.tail_length_m,
        tail_offset_m: s.tail_offset_m,
        diameter_m: s.max_diameter_m,
        nose_exponent: s.nose_exponent,
        tail_angle_rad: s.tail_angle_rad,
    }
}

/// The pressure hull: the file's `[pressure_hull]` or the documented defaults, with the
/// command line's overrides. Without the table, --wall-mm sets every wall (the default
/// choice is one wall throughout); with it, only the body tube's.
fn pressure_spec(
    args: &HullArgs,
    from_file: Option<PressureHullSpec>,
    hull: &MyringHull,
) -> Result<PressureHullSpec, Invalid> {
    let in_file = from_file.is_some();
    let mut spec = from_file.unwrap_or_else(|| PressureHullSpec::default_choices(hull));
    if let Some(m) = material(args)? {
        spec.material = m;
    }
    if let Some(mm) = args.wall_mm {
        spec.wall_m = check_wall_mm("--wall-mm", mm, hull.diameter_m)? * 1e-3;
        if !in_file {
            spec.nose_cap_thickness_m = spec.wall_m;
            spec.aft_thickness_m = spec.wall_m;
        }
    }
    if let Some(mm) = args.unsupported_mm {
        check_positive("--unsupported-mm", mm, "mm")?;
        spec.unsupported_length_m = mm * 1e-3;
    }
    if let Some(f0) = args.ovality {
        spec.collapse.ovality = check_ovality("--ovality", f0)?;
    }
    if let Some(a) = args.fabrication_factor {
        spec.collapse.fabrication_factor = check_fabrication_factor("--fabrication-factor", a)?;
    }
    Ok(spec)
}

fn material(args: &HullArgs) -> Result<Option<Material>, Invalid> {
    let checked =
        if let (Some(y), Some(e), Some(nu)) = (args.yield_mpa, args.youngs_gpa, args.poisson) {
            custom_material(["--yield-mpa", "--youngs-gpa", "--poisson"], y, e, nu)?
        } else if let Some(name) = &args.material {
            material_by_name("--material", name)?
        } else {
            return Ok(None);
        };
    Ok(Some(material_of(&checked, "custom material")))
}
