//! Axisymmetric hull geometry: the Myring profile (Myring 1976, as written by Prestero 2001
//! §2.2) and the integral properties every later step needs.
//!
//! A [`Body`] is a chain of [`Segment`]s along the axis, x measured aft from the (truncated)
//! nose tip. [`MyringHull`] is the paper's Table I parametrisation; it builds a [`Body`] of a
//! nose, a cylinder, an optional flange ring and a cubic tail.

use std::f64::consts::PI;

use crate::HullError;
use crate::quad::gauss;

/// One piece of an axisymmetric profile, in its own axial coordinate s ∈ [0, length()].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Segment {
    /// Myring nose: r(s) = R [1 − ((s + a_offset − a)/a)²]^(1/n). With n = 2 and a = R it is
    /// a hemisphere; a_offset cuts a flat face off the tip.
    Nose {
        /// a: length of the untruncated nose (m).
        length_m: f64,
        /// a_offset: length cut off the tip (m), 0 ≤ a_offset < a.
        offset_m: f64,
        /// R = d/2 (m).
        radius_m: f64,
        /// n: 2 is an ellipse; larger is blunter.
        exponent: f64,
    },
    /// A cylinder of constant radius.
    Cylinder {
        /// Length (m).
        length_m: f64,
        /// Radius (m).
        radius_m: f64,
    },
    /// Myring tail: r(s) = d/2 − (3d/(2c²) − tanθ/c) s² + (d/c³ − tanθ/c²) s³; r(c) = 0 and
    /// the slope at the end is −tanθ. c_offset cuts a flat base off the end.
    Tail {
        /// c: length of the untruncated tail (m).
        length_m: f64,
        /// c_offset: length cut off the end (m), 0 ≤ c_offset < c.
        offset_m: f64,
        /// d/2 (m).
        radius_m: f64,
        /// θ: the tail half-angle at its end (rad).
        angle_rad: f64,
    },
    /// The mirror image of an untruncated nose, closing a body (used for spheres and
    /// spheroids, the analytic checks): r(s) = R [1 − (s/l)²]^(1/n).
    RoundTail {
        /// Length (m).
        length_m: f64,
        /// Radius at its start (m).
        radius_m: f64,
        /// n, as for the nose.
        exponent: f64,
    },
}

impl Segment {
    /// Axial length of the segment as built (after truncation) (m).
    pub fn length(&self) -> f64 {
        match *self {
            Segment::Nose {
                length_m, offset_m, ..
            }
            | Segment::Tail {
                length_m, offset_m, ..
            } => length_m - offset_m,
            Segment::Cylinder { length_m, .. } | Segment::RoundTail { length_m, .. } => length_m,
        }
    }

    /// Radius at local position s (m); s is clamped to the segment.
    pub fn radius(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, self.length());
        match *self {
            Segment::Nose {
                length_m: a,
                offset_m,
                radius_m,
                exponent,
            } => {
                let u = (s + offset_m - a) / a;
                radius_m * (1.0 - u * u).max(0.0).powf(1.0 / exponent)
            }
            Segment::Cylinder { radius_m, .. } => radius_m,
            Segment::Tail {
                length_m: c,
                radius_m,
                angle_rad,
                ..
            } => {
                let (k2, k3) = tail_coefficients(2.0 * radius_m, c, angle_rad);
                radius_m - k2 * s * s + k3 * s * s * s
            }
            Segment::RoundTail {
                length_m,
                radius_m,
                exponent,
            } => {
                let u = s / length_m;
                radius_m * (1.0 - u * u).max(0.0).powf(1.0 / exponent)
            }
        }
    }

    /// ∫ r² ds in closed form, where one exists: the cylinder, the tail cubic (any θ) and
    /// the elliptic (n = 2) nose and round tail.
    pub fn radius_squared_integral_closed_form(&self) -> Option<f64> {
        match *self {
            Segment::Cylinder { length_m, radius_m } => Some(radius_m * radius_m * length_m),
            Segment::Tail {
                length_m: c,
                radius_m: r,
                angle_rad,
                ..
            } => {
                // (r − k2 s² + k3 s³)² integrated term by term from 0 to L.
                let (k2, k3) = tail_coefficients(2.0 * r, c, angle_rad);
                let l = self.length();
                Some(
                    r * r * l - 2.0 * r * k2 * l.powi(3) / 3.0
                        + r * k3 * l.powi(4) / 2.0
                        + k2 * k2 * l.powi(5) / 5.0
                        - k2 * k3 * l.powi(6) / 3.0
                        + k3 * k3 * l.powi(7) / 7.0,
                )
            }
            Segment::Nose {
                length_m: a,
                offset_m,
                radius_m,
                exponent: 2.0,
            } => {
                // r² = R²(1 − u²), u from (offset − a)/a to 0, ds = a du.
                let u0 = (offset_m - a) / a;
                Some(radius_m * radius_m * a * (-u0 + u0.powi(3) / 3.0))
            }
            Segment::RoundTail {
                length_m,
                radius_m,
                exponent: 2.0,
            } => Some(radius_m * radius_m * length_m * 2.0 / 3.0),
            _ => None,
        }
    }
}

/// The two coefficients of the Myring tail cubic, r = d/2 − k2 s² + k3 s³.
pub(crate) fn tail_coefficients(d: f64, c: f64, theta: f64) -> (f64, f64) {
    let t = theta.tan();
    (1.5 * d / (c * c) - t / c, d / c.powi(3) - t / (c * c))
}

/// An axisymmetric body: segments placed end to end from the nose tip (x = 0) aft.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    segments: Vec<Segment>,
    starts: Vec<f64>,
}

/// Gauss panels per segment for the integrals; 400 five-point panels give ~1e-10 relative
/// accuracy on the smooth segments and ~1e-7 on a blunt (n > 2) nose, whose slope is infinite
/// at the tip.
const PANELS: usize = 400;

impl Body {
    /// A body from its segments, nose first. Zero-length segments are allowed and ignored.
    pub fn new(segments: Vec<Segment>) -> Self {
        let mut starts = Vec::with_capacity(segments.len());
        let mut x = 0.0;
        for s in &segments {
            starts.push(x);
            x += s.length();
        }
        Self { segments, starts }
    }

    /// The segments, nose first.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Overall length (m).
    pub fn length(&self) -> f64 {
        self.segments.iter().map(Segment::length).sum()
    }

    /// Radius at x from the nose tip (m); 0 outside the body. At a step (a flange) the
    /// segment that starts at x wins.
    pub fn radius(&self, x: f64) -> f64 {
        if x < 0.0 || x > self.length() {
            return 0.0;
        }
        for (seg, &x0) in self.segments.iter().zip(&self.starts).rev() {
            if x >= x0 && seg.length() > 0.0 {
                return seg.radius(x - x0);
            }
        }
        0.0
    }

    /// ∫ f(x) r(x)^p dx over the body, segment by segment (x from the nose tip).
    pub fn integrate(&self, p: i32, f: impl Fn(f64) -> f64) -> f64 {
        self.segments
            .iter()
            .zip(&self.starts)
            .filter(|(s, _)| s.length() > 0.0)
            .map(|(s, &x0)| gauss(|u| f(x0 + u) * s.radius(u).powi(p), 0.0, s.length(), PANELS))
            .sum()
    }

    /// Displaced volume π ∫ r² dx (m³), with the closed forms where a segment has one.
    pub fn volume(&self) -> f64 {
        PI * self
            .segments
            .iter()
            .map(|s| {
                s.radius_squared_integral_closed_form()
                    .unwrap_or_else(|| gauss(|u| s.radius(u).powi(2), 0.0, s.length(), PANELS))
            })
            .sum::<f64>()
    }

    /// Centre of buoyancy: the centroid of the volume, aft of the nose tip (m).
    pub fn centroid_x(&self) -> f64 {
        self.integrate(2, |x| x) / self.integrate(2, |_| 1.0)
    }

    /// Largest radius (m).
    pub fn max_radius(&self) -> f64 {
        self.sample(4000)
            .iter()
            .map(|&(_, r)| r)
            .fold(0.0, f64::max)
    }

    /// Frontal area π r_max² (m²).
    pub fn frontal_area(&self) -> f64 {
        PI * self.max_radius().powi(2)
    }

    /// Plan (side-projected) area ∫ 2r dx (m²).
    pub fn plan_area(&self) -> f64 {
        2.0 * self.integrate(1, |_| 1.0)
    }

    /// Wetted area (m²): the surface of revolution, summed over conical frusta between
    /// closely spaced stations (robust where the slope is infinite, as at a round nose),
    /// plus the flat faces: a truncated tip or base, and the annuli of radius steps.
    pub fn wetted_area(&self) -> f64 {
        let mut area = 0.0;
        let mut prev_end: f64 = 0.0;
        for seg in self.segments.iter().filter(|s| s.length() > 0.0) {
            // Flat annulus where the radius jumps between segments (0 → r at the nose).
            let r0 = seg.radius(0.0);
            area += PI * (r0 * r0 - prev_end * prev_end).abs();
            let n = 20_000;
            let l = seg.length();
            let mut r_prev = r0;
            for i in 1..=n {
                let s = l * i as f64 / n as f64;
                let r = seg.radius(s);
                let ds = l / n as f64;
                area += PI * (r + r_prev) * ds.hypot(r - r_prev);
                r_prev = r;
            }
            prev_end = r_prev;
        }
        area + PI * prev_end * prev_end
    }

    /// (x, r) at `n + 1` evenly spaced stations from nose to tail, plus both sides of every
    /// step in radius, for plotting.
    pub fn sample(&self, n: usize) -> Vec<(f64, f64)> {
        let l = self.length();
        let mut pts: Vec<(f64, f64)> = (0..=n)
            .map(|i| {
                let x = l * i as f64 / n as f64;
                (x, self.radius(x))
            })
            .collect();
        for (seg, &x0) in self.segments.iter().zip(&self.starts) {
            if seg.length() > 0.0 {
                pts.push((x0, seg.radius(0.0)));
                pts.push((x0 + seg.length(), seg.radius(seg.length())));
            }
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts.dedup();
        pts
    }
}

/// The paper's Table I parametrisation of the Myring hull, plus the two shape parameters
/// Table I does not give (n and θ), in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MyringHull {
    /// a: nose length (m).
    pub nose_length_m: f64,
    /// a_offset: nose truncation (m).
    pub nose_offset_m: f64,
    /// b: mid-body length, flange included (m).
    pub mid_length_m: f64,
    /// b2: the aft part of the mid-body that is a flange ring of radius r_m (m); 0 for none.
    pub flange_length_m: f64,
    /// r_m: radius of the flange ring (m).
    pub flange_radius_m: f64,
    /// c: tail length (m).
    pub tail_length_m: f64,
    /// c_offset: tail truncation (m).
    pub tail_offset_m: f64,
    /// d: maximum diameter of the Myring profile (m); r_c = d/2.
    pub diameter_m: f64,
    /// n: nose exponent.
    pub nose_exponent: f64,
    /// θ: tail half-angle (rad).
    pub tail_angle_rad: f64,
}

impl MyringHull {
    /// The paper's Table I hull with n = 2 and θ = 25° (our choices; see docs/hull.md).
    pub fn paper() -> Self {
        Self {
            nose_length_m: 0.08414,
            nose_offset_m: 0.0,
            mid_length_m: 0.793,
            flange_length_m: 0.043,
            flange_radius_m: 0.09025,
            tail_length_m: 0.190,
            tail_offset_m: 0.0,
            diameter_m: 0.16828,
            nose_exponent: 2.0,
            tail_angle_rad: 25f64.to_radians(),
        }
    }

    /// Check every parameter; the error names the field, its value and the allowed range.
    pub fn validate(&self) -> Result<(), HullError> {
        let d = self.diameter_m;
        let r = |field: &'static str, value: f64, lo: f64, hi: f64, allowed: String| {
            if value.is_finite() && value >= lo && value <= hi {
                Ok(())
            } else {
                Err(HullError::OutOfRange {
                    field,
                    value,
                    allowed,
                })
            }
        };
        r(
            "diameter_m",
            d,
            f64::MIN_POSITIVE,
            100.0,
            "(0, 100] m".into(),
        )?;
        r(
            "nose_length_m",
            self.nose_length_m,
            0.0,
            100.0,
            "[0, 100] m".into(),
        )?;
        if self.nose_length_m > 0.0 {
            r(
                "nose_offset_m",
                self.nose_offset_m,
                0.0,
                self.nose_length_m * (1.0 - 1e-9),
                "[0, nose_length_m) m".into(),
            )?;
        } else {
            r(
                "nose_offset_m",
                self.nose_offset_m,
                0.0,
                0.0,
                "0 m (no nose)".into(),
            )?;
        }
        r(
            "mid_length_m",
            self.mid_length_m,
            0.0,
            100.0,
            "[0, 100] m".into(),
        )?;
        r(
            "flange_length_m",
            self.flange_length_m,
            0.0,
            self.mid_length_m,
            "[0, mid_length_m] m".into(),
        )?;
        r(
            "flange_radius_m",
            self.flange_radius_m,
            f64::MIN_POSITIVE,
            d,
            "(0, diameter_m] m".into(),
        )?;
        r(
            "tail_length_m",
            self.tail_length_m,
            0.0,
            100.0,
            "[0, 100] m".into(),
        )?;
        if self.tail_length_m > 0.0 {
            r(
                "tail_offset_m",
                self.tail_offset_m,
                0.0,
                self.tail_length_m * (1.0 - 1e-9),
                "[0, tail_length_m) m".into(),
            )?;
        } else {
            r(
                "tail_offset_m",
                self.tail_offset_m,
                0.0,
                0.0,
                "0 m (no tail)".into(),
            )?;
        }
        r(
            "nose_exponent",
            self.nose_exponent,
            1.0,
            10.0,
            "[1, 10]".into(),
        )?;
        let max = self.max_tail_angle_rad();
        r(
            "tail_angle_rad",
            self.tail_angle_rad,
            0.0,
            max,
            format!(
                "[0, {:.4}] rad (atan(3d/(2c)) = {:.1}°: a steeper tail bulges out)",
                max,
                max.to_degrees()
            ),
        )?;
        if self.length() <= 0.0 {
            return Err(HullError::OutOfRange {
                field: "mid_length_m",
                value: self.mid_length_m,
                allowed: "a hull of positive length".into(),
            });
        }
        Ok(())
    }

    /// The steepest tail angle for which the tail radius falls monotonically: the cubic's
    /// s² coefficient 3d/(2c²) − tanθ/c must not be negative.
    pub fn max_tail_angle_rad(&self) -> f64 {
        if self.tail_length_m > 0.0 {
            (1.5 * self.diameter_m / self.tail_length_m).atan()
        } else {
            std::f64::consts::FRAC_PI_2
        }
    }

    /// Overall length a − a_offset + b + c − c_offset (m).
    pub fn length(&self) -> f64 {
        self.nose_length_m - self.nose_offset_m + self.mid_length_m + self.tail_length_m
            - self.tail_offset_m
    }

    /// l_f: where the tail starts, from the nose tip (m).
    pub fn tail_start_m(&self) -> f64 {
        self.nose_length_m - self.nose_offset_m + self.mid_length_m
    }

    /// The profile as a [`Body`]: nose, cylinder (b − b2), flange ring (b2), tail.
    pub fn body(&self) -> Body {
        let r = 0.5 * self.diameter_m;
        Body::new(vec![
            Segment::Nose {
                length_m: self.nose_length_m,
                offset_m: self.nose_offset_m,
                radius_m: r,
                exponent: self.nose_exponent,
            },
            Segment::Cylinder {
                length_m: self.mid_length_m - self.flange_length_m,
                radius_m: r,
            },
            Segment::Cylinder {
                length_m: self.flange_length_m,
                radius_m: self.flange_radius_m,
            },
            Segment::Tail {
                length_m: self.tail_length_m,
                offset_m: self.tail_offset_m,
                radius_m: r,
                angle_rad: self.tail_angle_rad,
            },
        ])
    }
}

/// The integral properties of a body, computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyProperties {
    /// Overall length (m).
    pub length_m: f64,
    /// Largest diameter (m).
    pub max_diameter_m: f64,
    /// Displaced volume (m³).
    pub volume_m3: f64,
    /// Centre of buoyancy aft of the nose tip (m).
    pub centre_of_buoyancy_m: f64,
    /// Wetted area (m²).
    pub wetted_area_m2: f64,
    /// Frontal area (m²).
    pub frontal_area_m2: f64,
    /// Plan area (m²).
    pub plan_area_m2: f64,
}

impl BodyProperties {
    /// Compute the properties of `body`.
    pub fn of(body: &Body) -> Self {
        Self {
            length_m: body.length(),
            max_diameter_m: 2.0 * body.max_radius(),
            volume_m3: body.volume(),
            centre_of_buoyancy_m: body.centroid_x(),
            wetted_area_m2: body.wetted_area(),
            frontal_area_m2: body.frontal_area(),
            plan_area_m2: body.plan_area(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(r: f64) -> Body {
        Body::new(vec![
            Segment::Nose {
                length_m: r,
                offset_m: 0.0,
                radius_m: r,
                exponent: 2.0,
            },
            Segment::RoundTail {
                length_m: r,
                radius_m: r,
                exponent: 2.0,
            },
        ])
    }

    #[test]
    fn sphere_volume_centroid_and_area() {
        let b = sphere(0.3);
        let p = BodyProperties::of(&b);
        assert!((p.volume_m3 / (4.0 / 3.0 * PI * 0.027) - 1.0).abs() < 1e-12);
        assert!((p.centre_of_buoyancy_m - 0.3).abs() < 1e-9);
        assert!((p.wetted_area_m2 / (4.0 * PI * 0.09) - 1.0).abs() < 1e-4);
        assert!((p.plan_area_m2 / (PI * 0.09) - 1.0).abs() < 1e-5);
        assert!((p.frontal_area_m2 / (PI * 0.09) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn cylinder_volume_centroid_and_area() {
        let b = Body::new(vec![Segment::Cylinder {
            length_m: 2.0,
            radius_m: 0.1,
        }]);
        let p = BodyProperties::of(&b);
        assert!((p.volume_m3 - PI * 0.01 * 2.0).abs() < 1e-15);
        assert!((p.centre_of_buoyancy_m - 1.0).abs() < 1e-12);
        let area = 2.0 * PI * 0.1 * 2.0 + 2.0 * PI * 0.01;
        assert!((p.wetted_area_m2 / area - 1.0).abs() < 1e-12);
        assert!((p.plan_area_m2 - 0.4).abs() < 1e-12);
    }

    #[test]
    fn tail_closed_form_matches_quadrature_for_several_angles() {
        for deg in [0.0, 10.0, 25.0, 40.0, 53.0] {
            for offset in [0.0, 0.05] {
                let s = Segment::Tail {
                    length_m: 0.19,
                    offset_m: offset,
                    radius_m: 0.08414,
                    angle_rad: f64::to_radians(deg),
                };
                let closed = s.radius_squared_integral_closed_form().unwrap();
                let quad = gauss(|u| s.radius(u).powi(2), 0.0, s.length(), 50);
                assert!(
                    (closed / quad - 1.0).abs() < 1e-12,
                    "{deg}: {closed} vs {quad}"
                );
            }
        }
    }

    #[test]
    fn tail_ends_at_zero_radius_with_slope_minus_tan_theta() {
        let c = 0.19;
        let s = Segment::Tail {
            length_m: c,
            offset_m: 0.0,
            radius_m: 0.08414,
            angle_rad: 25f64.to_radians(),
        };
        assert!(s.radius(c).abs() < 1e-15);
        let h = 1e-6;
        let slope = (s.radius(c) - s.radius(c - h)) / h;
        assert!((slope + 25f64.to_radians().tan()).abs() < 1e-5, "{slope}");
        // Zero slope where it joins the cylinder.
        assert!(((s.radius(h) - s.radius(0.0)) / h).abs() < 1e-5);
    }

    #[test]
    fn nose_closed_form_matches_quadrature() {
        let s = Segment::Nose {
            length_m: 0.2,
            offset_m: 0.03,
            radius_m: 0.1,
            exponent: 2.0,
        };
        let closed = s.radius_squared_integral_closed_form().unwrap();
        let quad = gauss(|u| s.radius(u).powi(2), 0.0, s.length(), 50);
        assert!((closed / quad - 1.0).abs() < 1e-12);
    }

    #[test]
    fn paper_hull_is_valid_and_1067_mm_long() {
        let h = MyringHull::paper();
        h.validate().unwrap();
        assert!((h.length() - 1.06714).abs() < 1e-12);
        let b = h.body();
        assert!((b.radius(0.5) - 0.08414).abs() < 1e-15);
        assert!(
            (b.radius(0.85) - 0.09025).abs() < 1e-15,
            "inside the flange"
        );
        assert!(b.radius(h.length()).abs() < 1e-12);
    }

    #[test]
    fn steep_tail_is_refused_with_its_limit() {
        let mut h = MyringHull::paper();
        h.tail_angle_rad = 60f64.to_radians();
        let e = h.validate().unwrap_err().to_string();
        assert!(e.starts_with("`tail_angle_rad` = 1.047"), "{e}");
        assert!(e.contains("53.0°"), "{e}");
    }
}
