//! The depth rating: every failure mode of the pressure hull side by side, each with the
//! pressure at which it fails, and the smallest of them, with the mode that governs named.
//!
//! The parts: the body tube between its end caps ([`Tube`]), the nose cap ([`EndCap`]), and
//! aft either the tail as a pressure-bearing shell ([`TailShell`]) or a flat bulkhead with a
//! free-flooding tail. The modes: yield (von Mises), elastic buckling of the perfect shape,
//! and for the tube collapse with out-of-roundness (DNV-ST-F101, with the unsupported
//! length's elastic pressure; the standard's long-pipe value is shown beside it, not rated,
//! when the tube is shorter than Roark's critical length; see [`crate::pressure_hull`]).

use std::fmt;

use crate::end_cap::EndCap;
use crate::pressure_hull::{CollapseInputs, Material, Tube};
use crate::tail_shell::TailShell;

/// A part of the pressure hull.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The cylindrical body tube.
    Body,
    /// The cap at the nose.
    NoseCap,
    /// The tail, carrying the pressure as a shell.
    Tail,
    /// A flat bulkhead closing the body aft (the tail free-floods).
    AftCap,
}

impl fmt::Display for Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Part::Body => "body tube",
            Part::NoseCap => "nose cap",
            Part::Tail => "tail shell",
            Part::AftCap => "aft bulkhead",
        })
    }
}

/// A failure mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The largest von Mises stress reaches yield.
    Yield,
    /// Elastic buckling of the perfect shape (with a knock-down where stated).
    Buckling,
    /// Collapse with out-of-roundness (elastic–plastic interaction).
    Collapse,
    /// The same, by the standard as written for an infinitely long pipe: for reference.
    CollapseLongPipe,
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Mode::Yield => "yield",
            Mode::Buckling => "buckling",
            Mode::Collapse => "collapse, out-of-round",
            Mode::CollapseLongPipe => "collapse, long pipe",
        })
    }
}

/// One failure mode's limit.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeLimit {
    /// Which part.
    pub part: Part,
    /// Which mode.
    pub mode: Mode,
    /// How it was computed, for the report.
    pub method: String,
    /// The external pressure at which it fails (Pa).
    pub limit_pa: f64,
    /// Whether it counts for the rating (false: shown for reference).
    pub rated: bool,
}

/// What closes the body aft.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AftClosure {
    /// The tail shell carries the pressure (the paper's §4.1 checks the tail).
    Tail(TailShell),
    /// A flat bulkhead at the aft end of the body; the tail free-floods.
    Bulkhead(EndCap),
}

/// The pressure hull as a whole.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureHull {
    /// Its material.
    pub material: Material,
    /// The body tube.
    pub tube: Tube,
    /// Ovality and fabrication factor of the tube.
    pub collapse: CollapseInputs,
    /// The nose cap.
    pub nose: EndCap,
    /// The aft closure.
    pub aft: AftClosure,
}

/// Every mode's limit and the one that governs.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthRating {
    /// All modes, the rated ones and those for reference.
    pub modes: Vec<ModeLimit>,
    governing: usize,
}

fn cap_modes(part: Part, cap: &EndCap, m: &Material, out: &mut Vec<ModeLimit>) {
    match cap {
        EndCap::Hemisphere { .. } => out.push(ModeLimit {
            part,
            mode: Mode::Yield,
            method: "hemisphere, thick-sphere (Lamé) von Mises".into(),
            limit_pa: cap.yield_pressure(m),
            rated: true,
        }),
        EndCap::FlatPlate { edge, .. } => out.push(ModeLimit {
            part,
            mode: Mode::Yield,
            method: format!(
                "flat plate, {}, Roark Table 11.2 case {}",
                match edge {
                    crate::end_cap::EdgeSupport::Clamped => "clamped edge",
                    crate::end_cap::EdgeSupport::SimplySupported => "simply supported",
                },
                match edge {
                    crate::end_cap::EdgeSupport::Clamped => "10b",
                    crate::end_cap::EdgeSupport::SimplySupported => "10a",
                }
            ),
            limit_pa: cap.yield_pressure(m),
            rated: true,
        }),
    }
    if let Some((p, gamma)) = cap.buckling_pressure(m) {
        out.push(ModeLimit {
            part,
            mode: Mode::Buckling,
            method: format!("Zoelly × knock-down {gamma:.3} (NASA SP-8032)"),
            limit_pa: p,
            rated: true,
        });
    }
}

impl DepthRating {
    /// Rate `hull`.
    pub fn of(hull: &PressureHull) -> Self {
        let m = &hull.material;
        let t = &hull.tube;
        let mut modes = Vec::new();
        modes.push(ModeLimit {
            part: Part::Body,
            mode: Mode::Yield,
            method: "Lamé von Mises, inner surface".into(),
            limit_pa: m.yield_pa / t.von_mises_stress(1.0),
            rated: true,
        });
        let (p_buckle, long) = t.buckling_pressure(m);
        modes.push(ModeLimit {
            part: Part::Body,
            mode: Mode::Buckling,
            method: format!(
                "perfect tube, Roark Table 35 {} tube",
                if long { "long" } else { "short" }
            ),
            limit_pa: p_buckle,
            rated: true,
        });
        let c = t.collapse(m, &hull.collapse);
        modes.push(ModeLimit {
            part: Part::Body,
            mode: Mode::Collapse,
            method: format!(
                "DNV-ST-F101, f0 {}, α_fab {}{}",
                hull.collapse.ovality,
                hull.collapse.fabrication_factor,
                if long {
                    String::new()
                } else {
                    format!(", p_el × {:.2} for the length", c.length_factor)
                }
            ),
            limit_pa: c.collapse_pa,
            rated: true,
        });
        if !long {
            modes.push(ModeLimit {
                part: Part::Body,
                mode: Mode::CollapseLongPipe,
                method: "DNV-ST-F101 as written (infinitely long pipe)".into(),
                limit_pa: c.collapse_long_pa,
                rated: false,
            });
        }
        cap_modes(Part::NoseCap, &hull.nose, m, &mut modes);
        match &hull.aft {
            AftClosure::Tail(tail) => {
                let mem = tail.membrane();
                modes.push(ModeLimit {
                    part: Part::Tail,
                    mode: Mode::Yield,
                    method: format!(
                        "membrane von Mises, largest {:.0} mm aft of the flange",
                        mem.at_m * 1e3
                    ),
                    limit_pa: tail.yield_pressure(m),
                    rated: true,
                });
                modes.push(ModeLimit {
                    part: Part::Tail,
                    mode: Mode::Buckling,
                    method: "equivalent cone, NASA SP-8019, γ 0.75".into(),
                    limit_pa: tail.buckling_pressure(m),
                    rated: true,
                });
            }
            AftClosure::Bulkhead(cap) => cap_modes(Part::AftCap, cap, m, &mut modes),
        }
        let governing = modes
            .iter()
            .enumerate()
            .filter(|(_, l)| l.rated)
            .min_by(|a, b| a.1.limit_pa.total_cmp(&b.1.limit_pa))
            .map(|(i, _)| i)
            .expect("the body's modes are always rated");
        Self { modes, governing }
    }

    /// The mode that fails first.
    pub fn governing(&self) -> &ModeLimit {
        &self.modes[self.governing]
    }

    /// The rated depth: where the governing mode fails (m), in water of density `rho`.
    pub fn rated_depth_m(&self, rho: f64, g: f64) -> f64 {
        self.governing().limit_pa / (rho * g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::end_cap::EdgeSupport;
    use crate::geometry::MyringHull;

    fn paper_hull(wall: f64, aft: AftClosure) -> PressureHull {
        PressureHull {
            material: Material::aluminium_6061_t6(),
            tube: Tube {
                outer_radius_m: 0.08414,
                wall_m: wall,
                unsupported_length_m: 0.75,
            },
            collapse: CollapseInputs::default_choices(),
            nose: EndCap::Hemisphere {
                outer_radius_m: 0.08414,
                wall_m: wall,
            },
            aft,
        }
    }

    #[test]
    fn the_rating_is_the_smallest_rated_mode() {
        let tail = TailShell::of(&MyringHull::paper(), 0.00277);
        let r = DepthRating::of(&paper_hull(0.00277, AftClosure::Tail(tail)));
        let g = r.governing();
        for m in r.modes.iter().filter(|m| m.rated) {
            assert!(m.limit_pa >= g.limit_pa, "{m:?} below {g:?}");
        }
        // The thin tube collapses before anything yields, and the long-pipe value, lower
        // still, is shown but not rated.
        assert_eq!((g.part, g.mode), (Part::Body, Mode::Collapse));
        let long = r
            .modes
            .iter()
            .find(|m| m.mode == Mode::CollapseLongPipe)
            .unwrap();
        assert!(!long.rated && long.limit_pa < g.limit_pa);
        assert!((r.rated_depth_m(1000.0, 9.81) - g.limit_pa / 9810.0).abs() < 1e-9);
    }

    #[test]
    fn a_thin_flat_bulkhead_governs_when_it_is_the_weakest() {
        let plate = EndCap::FlatPlate {
            radius_m: 0.08,
            thickness_m: 0.003,
            edge: EdgeSupport::SimplySupported,
        };
        let r = DepthRating::of(&paper_hull(0.004, AftClosure::Bulkhead(plate)));
        assert_eq!(
            (r.governing().part, r.governing().mode),
            (Part::AftCap, Mode::Yield)
        );
    }
}
