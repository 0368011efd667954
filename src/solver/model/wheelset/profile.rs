//! The wheel's tread and flange profile (LM worn type) as a single-valued
//! function h(s), for placing the contacts and the tread nodes.

use glam::DVec2;

use super::{ProfilePoint, WheelsetDimensions, WheelsetError};

/// One piece of the profile in (s, h) coordinates.
#[derive(Clone, Debug, PartialEq)]
enum Segment {
    Line {
        start: DVec2,
        end: DVec2,
    },
    /// Circular arc. A concave arc (flange root, tread) has its centre on the
    /// air side, at the larger radius, and lies below it; a convex one above.
    Arc {
        centre: DVec2,
        radius: f64,
        concave: bool,
        start: DVec2,
        end: DVec2,
    },
}

impl Segment {
    fn start(&self) -> DVec2 {
        match self {
            Segment::Line { start, .. } | Segment::Arc { start, .. } => *start,
        }
    }

    fn end(&self) -> DVec2 {
        match self {
            Segment::Line { end, .. } | Segment::Arc { end, .. } => *end,
        }
    }

    /// h at lateral position s (within the segment's s-range).
    fn height(&self, s: f64) -> f64 {
        match *self {
            Segment::Line { start, end } => start.y + (s - start.x) * (end.y - start.y) / (end.x - start.x),
            Segment::Arc { centre, radius, concave, .. } => {
                let root = (radius * radius - (s - centre.x).powi(2)).max(0.0).sqrt();
                if concave {
                    centre.y - root
                } else {
                    centre.y + root
                }
            }
        }
    }

    /// dh/ds at s.
    fn slope(&self, s: f64) -> f64 {
        match *self {
            Segment::Line { start, end } => (end.y - start.y) / (end.x - start.x),
            Segment::Arc { centre, radius, concave, .. } => {
                let dx = s - centre.x;
                let root = (radius * radius - dx * dx).sqrt();
                if concave {
                    dx / root
                } else {
                    -dx / root
                }
            }
        }
    }

    /// Angles of the arc's ends about its centre (arcs never cross ±π: they
    /// lie wholly above or below their centre).
    fn arc_angles(centre: DVec2, start: DVec2, end: DVec2) -> (f64, f64) {
        let a = start - centre;
        let b = end - centre;
        (a.y.atan2(a.x), b.y.atan2(b.x))
    }

    fn length(&self) -> f64 {
        match *self {
            Segment::Line { start, end } => start.distance(end),
            Segment::Arc { centre, radius, start, end, .. } => {
                let (a, b) = Self::arc_angles(centre, start, end);
                radius * (b - a).abs()
            }
        }
    }

    /// Arc length from the segment's start to the point above s.
    fn length_to(&self, s: f64) -> f64 {
        match *self {
            Segment::Line { start, end } => self.length() * (s - start.x) / (end.x - start.x),
            Segment::Arc { centre, radius, start, .. } => {
                let p = DVec2::new(s, self.height(s));
                let (a, b) = Self::arc_angles(centre, start, p);
                radius * (b - a).abs()
            }
        }
    }

    /// Lateral position at arc length `l` from the segment's start.
    pub(super) fn s_at_length(&self, l: f64) -> f64 {
        match *self {
            Segment::Line { start, end } => start.x + (end.x - start.x) * l / self.length(),
            Segment::Arc { centre, radius, start, end, .. } => {
                let (a, b) = Self::arc_angles(centre, start, end);
                let phi = a + (b - a).signum() * l / radius;
                centre.x + radius * phi.cos()
            }
        }
    }
}

/// The wheel's outer contour from the flange back to the rim's outer face,
/// as a single-valued h(s): flange tip arc, flange face, root fillet, root
/// arc, tread arc, outer arc, outer taper.
///
/// ## Sign convention
/// s runs from the flange back outwards (towards the field side) for either
/// wheel; the radius grows towards the flange, so on the flange root and
/// tread dr/ds = −tan δ with δ the contact angle. In global y (towards the
/// left, high rail): the LEFT wheel has y = b/2 + s, its flange on the inner
/// side (towards −y), so dr/dy = −tan δ_L; the RIGHT wheel is the mirror,
/// y = −(b/2 + s), dr/dy = +tan δ_R.
#[derive(Clone, Debug, PartialEq)]
pub struct WheelProfile {
    taping_radius: f64,
    width: f64,
    segments: Vec<Segment>,
    /// Indices of the concave running surface (root fillet, root arc, tread
    /// arc), over which −dr/ds falls steadily from tan(flange angle) to 0.
    running: std::ops::Range<usize>,
    max_running_slope: f64,
}

impl WheelProfile {
    /// Builds the LM-type contour from its dimensions (validated positive).
    pub(super) fn lm(d: &WheelsetDimensions) -> Result<Self, WheelsetError> {
        let (w, p) = (&d.wheel, &d.profile);
        let field = |field: &str, message: String| WheelsetError::Field { field: field.into(), message };
        let gamma = p.flange_angle_deg.to_radians();

        // Tread arc: level at `tread_level_at`, through h = 0 at the taping line.
        let offset = p.tread_level_at - w.taping_line_offset;
        if offset.abs() >= p.tread_arc_radius {
            return Err(field("profile.tread_level_at", "must lie within tread_arc_radius of the taping line".into()));
        }
        let tread_centre = DVec2::new(p.tread_level_at, (p.tread_arc_radius.powi(2) - offset.powi(2)).sqrt());
        let level_point = DVec2::new(p.tread_level_at, tread_centre.y - p.tread_arc_radius);
        let tread_h = |s: f64| tread_centre.y - (p.tread_arc_radius.powi(2) - (s - tread_centre.x).powi(2)).sqrt();

        // Root arc: tangent to the tread arc at `root_arc_start`, same side.
        if !(p.root_arc_start < p.tread_level_at && p.tread_level_at - p.root_arc_start < p.tread_arc_radius) {
            return Err(field("profile.root_arc_start", "must lie inboard of tread_level_at, on the tread arc".into()));
        }
        let junction = DVec2::new(p.root_arc_start, tread_h(p.root_arc_start));
        let root_centre = junction + (tread_centre - junction) / p.tread_arc_radius * p.root_arc_radius;

        // Flange face: the line at the flange angle through the thickness gauge
        // point; `air` is its unit normal pointing out of the flange.
        let gauge = DVec2::new(p.flange_thickness, p.flange_gauge_height);
        let down = DVec2::new(gamma.cos(), -gamma.sin());
        let air = DVec2::new(gamma.sin(), gamma.cos());

        // Root fillet: centre on the face offset by its radius, internally
        // tangent to the root arc; of the two solutions, the one further down.
        let rf = p.flange_root_radius;
        if rf >= p.root_arc_radius {
            return Err(field("profile.flange_root_radius", "must be smaller than root_arc_radius".into()));
        }
        let q0 = gauge + air * rf;
        let wv = q0 - root_centre;
        let (b, c) = (wv.dot(down), wv.length_squared() - (p.root_arc_radius - rf).powi(2));
        let disc = b * b - c;
        if disc < 0.0 {
            return Err(field(
                "profile.flange_root_radius",
                "the fillet cannot join the flange face to the root arc".into(),
            ));
        }
        let fillet_centre = q0 + down * (-b + disc.sqrt());
        let face_foot = fillet_centre - air * rf;
        let root_top = root_centre + (fillet_centre - root_centre).normalize() * p.root_arc_radius;
        if face_foot.y > p.flange_gauge_height {
            return Err(field(
                "profile.flange_root_radius",
                format!(
                    "the fillet reaches {:.4} m up the flange face, above flange_gauge_height: the thickness would not be measured on the face",
                    face_foot.y
                ),
            ));
        }
        if !(root_top.x < p.root_arc_start && root_top.x > face_foot.x) {
            return Err(field("profile.root_arc_start", "the root fillet meets the root arc beyond its start".into()));
        }

        // Flange tip: arc tangent to the face, its top at the flange height,
        // cut by the flange back face (s = 0) on the far side of its apex.
        let rt = p.flange_tip_radius;
        let tip_h = p.flange_height - rt;
        let tip_s = gauge.x - (rt + (tip_h - gauge.y) * gamma.cos()) / gamma.sin();
        let tip_centre = DVec2::new(tip_s, tip_h);
        let tip_foot = tip_centre + air * rt;
        if !(tip_s > 0.0 && tip_s < rt) {
            return Err(field(
                "profile.flange_tip_radius",
                format!("the tip arc's centre lies {tip_s:.4} m from the flange back: the back face must cut the arc beyond its apex"),
            ));
        }
        if tip_foot.y < p.flange_gauge_height {
            return Err(field("profile.flange_tip_radius", "the tip arc reaches below flange_gauge_height".into()));
        }
        let back_top = DVec2::new(0.0, tip_h + (rt * rt - tip_s * tip_s).sqrt());

        // Outboard: a convex arc from the level point to the taper slope, then the taper.
        let beta = p.outer_taper.atan();
        let outer_centre = level_point - DVec2::new(0.0, p.outer_arc_radius);
        let taper_start = outer_centre + p.outer_arc_radius * DVec2::new(beta.sin(), beta.cos());
        if taper_start.x >= w.rim_width {
            return Err(field("profile.outer_arc_radius", "the outer arc runs past the rim's outer face".into()));
        }
        let outer_end = DVec2::new(w.rim_width, taper_start.y - p.outer_taper * (w.rim_width - taper_start.x));

        let arc = |centre, radius, concave, start, end| Segment::Arc { centre, radius, concave, start, end };
        let segments = vec![
            arc(tip_centre, rt, false, back_top, tip_foot),
            Segment::Line { start: tip_foot, end: face_foot },
            arc(fillet_centre, rf, true, face_foot, root_top),
            arc(root_centre, p.root_arc_radius, true, root_top, junction),
            arc(tread_centre, p.tread_arc_radius, true, junction, level_point),
            arc(outer_centre, p.outer_arc_radius, false, level_point, taper_start),
            Segment::Line { start: taper_start, end: outer_end },
        ];
        Ok(WheelProfile {
            taping_radius: w.taping_line_diameter / 2.0,
            width: w.rim_width,
            segments,
            running: 2..5,
            max_running_slope: gamma.tan(),
        })
    }

    /// Radius at the taping line.
    pub fn taping_radius(&self) -> f64 {
        self.taping_radius
    }

    /// Rim width: the profile spans s ∈ [0, width].
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Lateral range (s) of the running surface, flange root to the tread's level point.
    pub fn running_surface(&self) -> (f64, f64) {
        (self.segments[self.running.start].start().x, self.segments[self.running.end - 1].end().x)
    }

    fn segment_at(&self, s: f64) -> Result<&Segment, WheelsetError> {
        let tol = 1e-12;
        if !(s >= -tol && s <= self.width + tol) {
            return Err(WheelsetError::OffProfile { s, width: self.width });
        }
        Ok(self.segments.iter().find(|seg| s <= seg.end().x).unwrap_or(&self.segments[self.segments.len() - 1]))
    }

    /// Rolling radius at lateral position s from the flange back (the outer
    /// contour; at s = 0 the top of the flange back face).
    pub fn radius_at(&self, s: f64) -> Result<f64, WheelsetError> {
        Ok(self.taping_radius + self.segment_at(s)?.height(s))
    }

    /// dr/ds at s (negative on the flange root and tread: see the type's doc).
    pub fn slope_at(&self, s: f64) -> Result<f64, WheelsetError> {
        Ok(self.segment_at(s)?.slope(s))
    }

    /// The point of the flange root or tread where −dr/ds = `tan_delta`, the
    /// tangent of the contact angle (0 ≤ tan δ ≤ tan of the flange angle).
    /// There −dr/ds falls steadily outwards, so the point is unique.
    pub fn point_with_slope(&self, tan_delta: f64) -> Result<ProfilePoint, WheelsetError> {
        let out_of_range = WheelsetError::SlopeOutOfRange { tan_delta, max: self.max_running_slope };
        if !(tan_delta >= 0.0 && tan_delta <= self.max_running_slope) {
            return Err(out_of_range);
        }
        let sin = tan_delta / (1.0 + tan_delta * tan_delta).sqrt();
        for seg in &self.segments[self.running.clone()] {
            if let Segment::Arc { centre, radius, start, end, .. } = *seg {
                // On a concave arc −dh/ds = (c_s − s)/√(R² − (s − c_s)²) = tan δ.
                let s = centre.x - radius * sin;
                if s >= start.x - 1e-12 && s <= end.x + 1e-12 {
                    let s = s.clamp(start.x, end.x);
                    return Ok(ProfilePoint {
                        s,
                        radius: self.taping_radius + seg.height(s),
                        profile_curvature: 1.0 / radius,
                    });
                }
            }
        }
        Err(out_of_range)
    }

    /// Smallest radius of the contour (at the rim's outer face).
    pub(super) fn lowest_radius(&self) -> f64 {
        self.segments.iter().map(|s| s.start().y.min(s.end().y)).fold(f64::INFINITY, f64::min) + self.taping_radius
    }

    /// Contour length from the flange back to the point above s.
    pub(super) fn length_at(&self, s: f64) -> f64 {
        let mut l = 0.0;
        for seg in &self.segments {
            if s <= seg.end().x {
                return l + seg.length_to(s.max(seg.start().x));
            }
            l += seg.length();
        }
        l
    }

    /// Lateral position at contour length `l` from the flange back.
    pub(super) fn s_at_length(&self, l: f64) -> f64 {
        let mut rest = l;
        for seg in &self.segments {
            let len = seg.length();
            if rest <= len {
                return seg.s_at_length(rest.max(0.0));
            }
            rest -= len;
        }
        self.width
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::{geometry, DELTA_HIGH_DEG, DELTA_LOW_DEG};
    use super::*;
    use crate::solver::model::contact::Side;

    /// Central difference of the profile radius.
    fn numeric_slope(profile: &WheelProfile, s: f64) -> f64 {
        let e = 1e-7;
        (profile.radius_at(s + e).unwrap() - profile.radius_at(s - e).unwrap()) / (2.0 * e)
    }

    #[test]
    fn profile_has_the_lm_flange_and_taping_line() {
        let g = geometry();
        let p = g.profile();
        let d = &g.dimensions().profile;
        assert_eq!(p.radius_at(0.070).unwrap(), 0.420);
        // Flange height: the highest point of the contour, sampled every µm.
        let top = (0..=40_000).map(|i| p.radius_at(i as f64 * 1e-6).unwrap()).fold(f64::MIN, f64::max);
        assert!((top - 0.420 - d.flange_height).abs() < 1e-9, "flange top {top}");
        // Flange thickness at the gauge height, by bisection on the flange face.
        let (mut a, mut b) = (0.015, 0.040);
        for _ in 0..100 {
            let m = 0.5 * (a + b);
            if p.radius_at(m).unwrap() - 0.420 > d.flange_gauge_height {
                a = m;
            } else {
                b = m;
            }
        }
        assert!((a - d.flange_thickness).abs() < 1e-9, "flange thickness {a}");
        // The contour is smooth: no jump in radius or slope at the joints.
        for pair in p.segments.windows(2) {
            let (x, y) = (pair[0].end(), pair[1].start());
            assert!(x.distance(y) < 1e-12, "{x} vs {y}");
            assert!((pair[0].slope(x.x) - pair[1].slope(y.x)).abs() < 1e-9);
        }
    }

    #[test]
    fn contact_slopes_land_on_flange_root_and_tread() {
        let g = geometry();
        let p = g.profile();
        let d = &g.dimensions().profile;
        let face_foot = p.segments[2].start().x;
        for (delta, lo, hi, name) in [
            (DELTA_HIGH_DEG, face_foot, d.root_arc_start, "flange root"),
            (DELTA_LOW_DEG, d.root_arc_start, d.tread_level_at, "tread"),
            (4.26, d.root_arc_start, d.tread_level_at, "tread (straight track)"),
        ] {
            let t = delta.to_radians().tan();
            let q = p.point_with_slope(t).unwrap();
            assert!(q.s > lo && q.s < hi, "{name}: δ {delta}° at s = {}", q.s);
            assert!((numeric_slope(p, q.s) + t).abs() < 1e-6, "{name}: slope {}", numeric_slope(p, q.s));
            assert!((q.radius - p.radius_at(q.s).unwrap()).abs() < 1e-15);
            println!("δ = {delta}°: s = {:.2} mm from the flange back, r = {:.2} mm", q.s * 1e3, q.radius * 1e3);
        }
        // On the R500 tread arc the point is where its radius makes angle δ with the vertical.
        let q = p.point_with_slope(DELTA_LOW_DEG.to_radians().tan()).unwrap();
        let expected = d.tread_level_at - d.tread_arc_radius * DELTA_LOW_DEG.to_radians().sin();
        assert!((q.s - expected).abs() < 1e-12);
        // The global contact point of the left (high-rail) wheel: dr/dy = −tan δ_L there.
        let c = g.contact_point(Side::Left, DELTA_HIGH_DEG.to_radians()).unwrap();
        assert!(c.x == 0.0 && c.z < 0.0 && c.y > 0.0);
        let r = |y: f64| p.radius_at(g.profile_position(Side::Left, y)).unwrap();
        let drdy = (r(c.y + 1e-7) - r(c.y - 1e-7)) / 2e-7;
        assert!((drdy + DELTA_HIGH_DEG.to_radians().tan()).abs() < 1e-6, "{drdy}");
        for bad in [-0.1, 80f64.to_radians().tan(), f64::NAN] {
            assert!(matches!(p.point_with_slope(bad), Err(WheelsetError::SlopeOutOfRange { .. })));
        }
    }
}
