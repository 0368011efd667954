//! The track: two canted rails as lines of beam nodes, and the sleeper
//! supports under them.

use glam::{DVec2, DVec3};

use crate::solver::model::contact::Side;
use crate::solver::scenario::Scenario;

/// The orientation of a canted rail's cross-section. The profile's own
/// coordinates (y′ lateral, z′ up, as in the rail profile asset) map to global
/// axes through `lateral` and `vertical`; the cant tilts the head towards the
/// track centre.
#[derive(Clone, Copy, Debug)]
pub struct RailFrame {
    pub lateral: DVec3,
    pub vertical: DVec3,
}

impl RailFrame {
    /// The canted frame of one rail: rotation by atan(cant) about x, the top
    /// of each rail leaning towards the track centre.
    pub fn canted(side: Side, cant: f64) -> Self {
        let beta = cant.atan();
        let s = side.sign();
        RailFrame {
            lateral: DVec3::new(0.0, beta.cos(), s * beta.sin()),
            vertical: DVec3::new(0.0, -s * beta.sin(), beta.cos()),
        }
    }

    /// The cant angle β (radians).
    pub fn cant_angle(cant: f64) -> f64 {
        cant.atan()
    }

    /// A profile-plane vector (y′, z′) in global axes.
    pub fn to_global(&self, v: DVec2) -> DVec3 {
        v.x * self.lateral + v.y * self.vertical
    }
}

/// One sleeper support under one rail: its centre and the rail nodes (indices
/// along the rail) that share its spring and damper.
#[derive(Clone, Debug)]
pub struct SleeperSupport {
    pub x: f64,
    pub nodes: Vec<usize>,
}

/// The node stations of a rail and its sleeper supports.
#[derive(Clone, Debug)]
pub struct RailLayout {
    /// x of each beam node, from −L/2 to L/2; x = 0 (under the wheelset) is a
    /// node.
    pub node_x: Vec<f64>,
    pub supports: Vec<SleeperSupport>,
}

impl RailLayout {
    /// Elements of equal length, at most `mesh.rail_element_length`, an even
    /// number of them so that the contact at x = 0 is a node. Sleepers every
    /// `sleeper_spacing`, at x = (k + ½) spacing − `track.wheel_offset`: with
    /// no offset the wheelset stands at mid-span between two sleepers and the
    /// track is mirror-symmetric about x = 0 (the paper does not say where).
    pub fn new(scenario: &Scenario) -> Self {
        let t = &scenario.track;
        let length = t.rail_length;
        let mut elements = (length / scenario.mesh.rail_element_length).ceil() as usize;
        elements += elements % 2;
        let h = length / elements as f64;
        let node_x: Vec<f64> = (0..=elements).map(|i| -length / 2.0 + i as f64 * h).collect();
        let half_count = ((length / 2.0 - t.sleeper_spacing / 2.0) / t.sleeper_spacing + 1e-9).floor() as i64;
        let mut supports = Vec::new();
        for k in -half_count - 2..=half_count + 1 {
            let x = (k as f64 + 0.5) * t.sleeper_spacing - t.wheel_offset;
            if x.abs() >= length / 2.0 {
                continue;
            }
            let mut nodes: Vec<usize> =
                (0..node_x.len()).filter(|&i| (node_x[i] - x).abs() <= t.sleeper_width / 2.0 + 1e-9 * length).collect();
            if nodes.is_empty() {
                let nearest = ((x + length / 2.0) / h).round() as usize;
                nodes.push(nearest.min(elements));
            }
            supports.push(SleeperSupport { x, nodes });
        }
        RailLayout { node_x, supports }
    }

    /// Index of the node at x = 0.
    pub fn middle_node(&self) -> usize {
        self.node_x.len() / 2
    }

    /// The stations (first and last index) of a solid segment of `length`
    /// centred at x = 0: those within ±length/2, or None for 0 (beams only).
    pub fn solid_stations(&self, length: f64) -> Option<(usize, usize)> {
        if !(length > 0.0) {
            return None;
        }
        let tolerance = 1e-9 * self.node_x.len() as f64;
        let from = self.node_x.partition_point(|&x| x < -length / 2.0 - tolerance);
        let to = self.node_x.partition_point(|&x| x <= length / 2.0 + tolerance) - 1;
        (to > from).then_some((from, to))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_layout_has_sixty_sleepers_of_three_nodes_and_a_middle_node() {
        let s = Scenario::from_toml_str(
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300.toml")),
            "c",
            &[],
        )
        .unwrap();
        let layout = RailLayout::new(&s);
        assert_eq!(layout.node_x.len(), 721);
        assert!(layout.node_x[layout.middle_node()].abs() < 1e-12);
        assert_eq!(layout.supports.len(), 60);
        assert!(layout.supports.iter().all(|s| s.nodes.len() == 3));
        assert!((layout.supports[0].x + 17.7).abs() < 1e-9);
    }

    /// The wheel offset moves the sleepers under the fixed wheelset: at 0.15 m
    /// none is symmetric about x = 0 any more; at half a bay one stands under
    /// the wheel and the layout is symmetric again.
    #[test]
    fn wheel_offset_shifts_the_sleepers_under_the_wheelset() {
        let text = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300.toml"));
        let with = |offset: f64| {
            let s = Scenario::from_toml_str(text, "c", &[format!("track.wheel_offset={offset}")]).unwrap();
            RailLayout::new(&s)
        };
        let symmetric = |l: &RailLayout| l.supports.iter().all(|a| l.supports.iter().any(|b| (a.x + b.x).abs() < 1e-9));
        let shifted = with(0.15);
        assert!(shifted.supports.iter().all(|s| s.nodes.len() == 3));
        assert!(shifted.supports.iter().any(|s| (s.x - 0.15).abs() < 1e-9) && !symmetric(&shifted));
        let over = with(0.3);
        assert!(over.supports.iter().any(|s| s.x.abs() < 1e-9) && symmetric(&over));
        assert!(symmetric(&with(0.0)));
        let e = Scenario::from_toml_str(text, "c", &["track.wheel_offset=0.31".into()]).unwrap_err().to_string();
        assert!(e.contains("track.wheel_offset") && e.contains("half a sleeper bay"), "{e}");
    }

    #[test]
    fn canted_frames_lean_towards_the_track_centre() {
        let left = RailFrame::canted(Side::Left, 0.025);
        let right = RailFrame::canted(Side::Right, 0.025);
        assert!(left.vertical.y < 0.0 && right.vertical.y > 0.0);
        for f in [left, right] {
            assert!((DVec3::X.cross(f.lateral) - f.vertical).length() < 1e-12);
        }
    }
}
