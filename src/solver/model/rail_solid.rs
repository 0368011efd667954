//! A length of rail as a solid: the profile's [`SectionMesh`] extruded along
//! the track into 15-node wedges (C3D15), one layer of elements between
//! consecutive stations. A station plane holds every section node; the plane
//! half-way between two stations holds the section's corner nodes only (the
//! wedges' mid-edge nodes along x).

use glam::{DVec2, DVec3};

use crate::solver::model::section_mesh::SectionMesh;
use crate::solver::model::wheelset::SolidMesh;

/// The extruded rail and where its nodes are.
#[derive(Clone, Debug)]
pub struct RailSolid {
    pub mesh: SolidMesh,
    /// Track coordinate x of each station, increasing.
    pub stations: Vec<f64>,
    /// Per station, the node of each section node.
    station_nodes: Vec<Vec<usize>>,
    /// The section node of each node.
    pub section_node: Vec<usize>,
}

impl RailSolid {
    /// Extrudes `section` through `stations` (at least two, increasing); a
    /// section point p at track coordinate x goes to `place(p, x)`, which must
    /// keep the section's orientation: (y′, z′, x) right-handed.
    pub fn extrude(section: &SectionMesh, stations: &[f64], place: impl Fn(DVec2, f64) -> DVec3) -> RailSolid {
        let corner_slot: Vec<Option<usize>> = section
            .is_corner
            .iter()
            .scan(0, |next, &c| {
                Some(c.then(|| {
                    *next += 1;
                    *next - 1
                }))
            })
            .collect();
        let corners = corner_slot.iter().flatten().count();
        let corner_nodes: Vec<usize> = (0..section.nodes.len()).filter(|&i| section.is_corner[i]).collect();
        let mut nodes = Vec::new();
        let mut section_node = Vec::new();
        let mut station_nodes: Vec<Vec<usize>> = Vec::with_capacity(stations.len());
        let mut middle_nodes: Vec<Vec<usize>> = Vec::with_capacity(stations.len().saturating_sub(1));
        for (k, &x) in stations.iter().enumerate() {
            if k > 0 {
                let xm = (stations[k - 1] + x) / 2.0;
                let first = nodes.len();
                nodes.extend(
                    section.nodes.iter().zip(&section.is_corner).filter(|(_, &c)| c).map(|(&p, _)| place(p, xm)),
                );
                middle_nodes.push((first..first + corners).collect());
                section_node.extend(&corner_nodes);
            }
            let first = nodes.len();
            nodes.extend(section.nodes.iter().map(|&p| place(p, x)));
            section_node.extend(0..section.nodes.len());
            station_nodes.push((first..first + section.nodes.len()).collect());
        }
        let mut wedge15 = Vec::with_capacity(section.triangles.len() * middle_nodes.len());
        for (k, middle) in middle_nodes.iter().enumerate() {
            let (a, b) = (&station_nodes[k], &station_nodes[k + 1]);
            for t in &section.triangles {
                let mid = |n: usize| middle[corner_slot[n].expect("a triangle's first three nodes are corners")];
                wedge15.push([
                    a[t[0]],
                    a[t[1]],
                    a[t[2]],
                    b[t[0]],
                    b[t[1]],
                    b[t[2]],
                    a[t[3]],
                    a[t[4]],
                    a[t[5]],
                    b[t[3]],
                    b[t[4]],
                    b[t[5]],
                    mid(t[0]),
                    mid(t[1]),
                    mid(t[2]),
                ]);
            }
        }
        RailSolid {
            mesh: SolidMesh { nodes, hex20: Vec::new(), wedge15 },
            stations: stations.to_vec(),
            station_nodes,
            section_node,
        }
    }

    /// The nodes of station `k`, by section node.
    pub fn station(&self, k: usize) -> &[usize] {
        &self.station_nodes[k]
    }
}

#[cfg(test)]
mod tests {
    use faer::Mat;

    use super::*;
    use crate::solver::model::assembly::{Assembler, Dampers};
    use crate::solver::model::constraints::DofReduction;
    use crate::solver::model::elements::solid::{min_jacobian, SolidElementKind};
    use crate::solver::model::section::RailProfile;
    use crate::solver::numerics::eigen::{modes_below, LanczosOptions};
    use crate::solver::scenario::material::Material;

    /// Motion of one station plane in a mode: mean lateral and vertical
    /// translation and the twist about x (least squares over its nodes).
    #[derive(Clone, Copy, Debug)]
    struct PlaneMotion {
        lateral: f64,
        vertical: f64,
        twist: f64,
    }

    /// The simply supported CHN60 rail of span `span` as a solid: end planes
    /// held in their own plane (u_y = u_z = 0, warping free), the mid-span
    /// plane held axially (where the first harmonic has no axial motion; a
    /// single held node would be a point constraint, softer the finer the mesh). Returns the frequencies (Hz) below `max_hz` with
    /// the mid-span and eighth-span plane motions of each mode.
    /// `layers` must be a multiple of 8.
    fn simply_supported(span: f64, layers: usize, size: f64, max_hz: f64) -> Vec<(f64, PlaneMotion, PlaneMotion)> {
        let profile = RailProfile::chn60().unwrap();
        let section = SectionMesh::new(&profile, size).unwrap();
        let stations: Vec<f64> = (0..=layers).map(|k| span * k as f64 / layers as f64).collect();
        let rail = RailSolid::extrude(&section, &stations, |p, x| DVec3::new(x, p.x, p.y));
        let material = Material::default();
        let ndof = 3 * rail.mesh.nodes.len();
        let mut assembler = Assembler::new(ndof);
        assembler.add_solid_mesh(&rail.mesh, 0, &material).unwrap();
        let matrices = assembler.finish(Dampers::NONE);
        let mut fixed: Vec<usize> =
            [0, layers].iter().flat_map(|&k| rail.station(k).iter().flat_map(|&n| [3 * n + 1, 3 * n + 2])).collect();
        fixed.extend(rail.station(layers / 2).iter().map(|&n| 3 * n));
        let reduction = DofReduction::new(ndof, &fixed, &[], |_| false).unwrap();
        let (k, m) = (reduction.reduce(&matrices.stiffness), reduction.reduce(&matrices.mass));
        let omega2 = (2.0 * std::f64::consts::PI * max_hz).powi(2);
        let modes = modes_below(&k, &m, omega2, &LanczosOptions::default()).unwrap();
        let u: Mat<f64> = reduction.expand(modes.vectors.as_ref());
        let centroid = profile.properties().unwrap().centroid;
        let motion = |station: usize, j: usize| {
            let nodes = rail.station(station);
            let (mut v, mut w, mut twist, mut r2) = (0.0, 0.0, 0.0, 0.0);
            for (i, &n) in nodes.iter().enumerate() {
                let r = section.nodes[i] - centroid;
                let (uy, uz) = (u[(3 * n + 1, j)], u[(3 * n + 2, j)]);
                v += uy;
                w += uz;
                twist += r.x * uz - r.y * uy;
                r2 += r.length_squared();
            }
            let count = nodes.len() as f64;
            PlaneMotion { lateral: v / count, vertical: w / count, twist: twist / r2 }
        };
        modes
            .eigenvalues
            .iter()
            .enumerate()
            .map(|(j, &w2)| {
                (w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI), motion(layers / 2, j), motion(layers / 8, j))
            })
            .collect()
    }

    fn hz(omega2: f64) -> f64 {
        omega2.sqrt() / (2.0 * std::f64::consts::PI)
    }

    /// Timoshenko's first simply supported frequency (Hz) of the CHN60 beam in
    /// the plane of second moment `i`: det[[κGA k² − ρA ω², −κGA k],
    /// [−κGA k, EI k² + κGA − ρI ω²]] = 0 with k = π/L.
    fn timoshenko(span: f64, i: f64, kappa: f64) -> f64 {
        let s = RailProfile::chn60().unwrap().properties().unwrap();
        let m = Material::default();
        let (e, g, rho, k) = (m.youngs_modulus, m.shear_modulus(), m.density, std::f64::consts::PI / span);
        let (ka, ra, ri) = (kappa * g * s.area, rho * s.area, rho * i);
        let (a, b, c) = (ra * ri, -(ra * (e * i * k * k + ka) + ri * ka * k * k), ka * k * k * e * i * k * k);
        hz((-b - (b * b - 4.0 * a * c).sqrt()) / (2.0 * a))
    }

    /// Vlasov's coupled lateral–torsional pair (Hz) of the simply supported
    /// CHN60 beam whose shear centre lies e below its centroid, v_s and θ ∝
    /// sin(πx/L): K = diag(EI_l k⁴ s, GJ k² + EΓ k⁴), M = ρ[[A, −Ae],
    /// [−Ae, I_p + Ae²]], with J, Γ and e from the warping solve; with a
    /// lateral shear coefficient κ the bending term is softened by Timoshenko's
    /// s = 1/(1 + EI_l k²/(κGA)), without it s = 1.
    fn vlasov(span: f64, kappa: Option<f64>) -> [f64; 2] {
        let s = RailProfile::chn60().unwrap().properties().unwrap();
        let m = Material::default();
        let (e, g, rho, k) = (m.youngs_modulus, m.shear_modulus(), m.density, std::f64::consts::PI / span);
        let softening = kappa.map_or(1.0, |kappa| 1.0 / (1.0 + e * s.i_lateral * k * k / (kappa * g * s.area)));
        let ecc = s.centroid.y - s.shear_centre.y;
        let k11 = e * s.i_lateral * k.powi(4) * softening;
        let k22 = g * s.torsion_constant * k * k + e * s.warping_constant * k.powi(4);
        let (m11, m12, m22) =
            (rho * s.area, -rho * s.area * ecc, rho * (s.i_vertical + s.i_lateral + s.area * ecc * ecc));
        // det(K − ω² M) = 0: (m11 m22 − m12²) ω⁴ − (k11 m22 + k22 m11) ω² + k11 k22 = 0.
        let (a, b, c) = (m11 * m22 - m12 * m12, -(k11 * m22 + k22 * m11), k11 * k22);
        let root = (b * b - 4.0 * a * c).sqrt();
        [hz((-b - root) / (2.0 * a)), hz((-b + root) / (2.0 * a))]
    }

    /// The first-harmonic modes of a simply supported solid rail: the
    /// eighth-span plane moves sin(π/8) as much as mid-span. Returns the
    /// vertical ones and the lateral–torsional ones (Hz).
    fn first_harmonics(modes: &[(f64, PlaneMotion, PlaneMotion)]) -> (Vec<f64>, Vec<f64>) {
        let size = |p: &PlaneMotion| p.lateral.abs() + p.vertical.abs() + 0.1 * p.twist.abs();
        let first = |mid: &PlaneMotion, eighth: &PlaneMotion| {
            (size(eighth) / size(mid) - (std::f64::consts::PI / 8.0).sin()).abs() < 0.05
        };
        let pick = |vertical: bool| {
            modes
                .iter()
                .filter(|(_, m, q)| first(m, q) && (m.vertical.abs() > 10.0 * m.lateral.abs()) == vertical)
                .map(|(f, _, _)| *f)
                .collect()
        };
        (pick(true), pick(false))
    }

    #[test]
    fn extruded_wedges_have_positive_jacobians_and_the_profile_volume() {
        let profile = RailProfile::chn60().unwrap();
        let section = SectionMesh::new(&profile, 0.012).unwrap();
        let rail = RailSolid::extrude(&section, &[0.0, 0.1, 0.25], |p, x| DVec3::new(x, p.x, p.y));
        assert_eq!(rail.mesh.wedge15.len(), 2 * section.triangles.len());
        let corners = section.is_corner.iter().filter(|&&c| c).count();
        assert_eq!(rail.mesh.nodes.len(), 3 * section.nodes.len() + 2 * corners);
        for e in &rail.mesh.wedge15 {
            let coords: Vec<DVec3> = e.iter().map(|&n| rail.mesh.nodes[n]).collect();
            assert!(min_jacobian(SolidElementKind::Wedge15, &coords).unwrap() > 0.0);
        }
    }

    /// Long-span checks of the solid rail against beam theory with the
    /// section's own properties (closed forms, solved by hand below):
    /// - vertical bending, first mode of a 4.8 m span: Timoshenko's
    ///   simply supported frequency (shear there moves it by about 1 %, so
    ///   the borrowed κ hardly matters);
    /// - the coupled lateral–torsional pair: Vlasov's equations for a section
    ///   whose shear centre lies e below its centroid, v_s and θ ∝ sin(πx/L):
    ///   K = diag(EI_l k⁴, GJ k² + EΓ k⁴), M = ρ[[A, −Ae], [−Ae, I_p + Ae²]],
    ///   with J, Γ and e from the warping solve. Shear is neglected there
    ///   (about 0.1 % at this span).
    #[test]
    fn long_simply_supported_solid_rail_equals_beam_theory() {
        let span = 4.8;
        let modes = simply_supported(span, 24, 0.012, 150.0);
        let s = RailProfile::chn60().unwrap().properties().unwrap();
        let vertical_theory = timoshenko(span, s.i_vertical, s.shear_coefficient_vertical);
        let coupled_theory = vlasov(span, None);
        let (vertical, lateral) = first_harmonics(&modes);
        eprintln!("vertical solid {vertical:?} theory {vertical_theory}; lateral-torsional solid {lateral:?} theory {coupled_theory:?}");
        assert!((vertical[0] - vertical_theory).abs() < 0.01 * vertical_theory);
        for (solid, theory) in lateral.iter().zip(coupled_theory) {
            assert!((solid - theory).abs() < 0.01 * theory, "{solid} vs {theory}");
        }
        assert_eq!(lateral.len(), 2);
    }

    /// The pinned–pinned span (0.6 m, the sleeper spacing): the solid rail
    /// against the closed forms above, at two section meshes.
    /// - Vertical: Timoshenko with the borrowed κ = 0.39 within 1 %.
    /// - Lateral: the uncoupled Timoshenko beam (what a centroid beam without
    ///   the shear-centre offset gives) is far too stiff; Vlasov's coupled pair
    ///   with the offset, warping and lateral shear comes close, the rest
    ///   being the section's own distortion (web bending), which only the
    ///   solid has. Measured (section 12 mm, 16 layers): solid 500.8 / 826.3 Hz;
    ///   uncoupled 561.6 Hz; Vlasov with shear 510.5 / 883.0 Hz.
    #[test]
    fn pinned_pinned_solid_rail_against_beam_theories() {
        let s = RailProfile::chn60().unwrap().properties().unwrap();
        let span = 0.6;
        let (coarse, fine) = (simply_supported(span, 16, 0.012, 1200.0), simply_supported(span, 16, 0.008, 1200.0));
        let (vertical, lateral) = first_harmonics(&coarse);
        let (vertical_fine, lateral_fine) = first_harmonics(&fine);
        let uncoupled = timoshenko(span, s.i_lateral, s.shear_coefficient_lateral);
        let coupled = vlasov(span, Some(s.shear_coefficient_lateral));
        let vertical_theory = timoshenko(span, s.i_vertical, s.shear_coefficient_vertical);
        eprintln!(
            "0.6 m pinned–pinned: solid vertical {vertical:?} (finer {vertical_fine:?}), Timoshenko {vertical_theory:.1}; \
             solid lateral–torsional {lateral:?} (finer {lateral_fine:?}); uncoupled beam {uncoupled:.1}; \
             Vlasov with shear {coupled:?}"
        );
        assert_eq!((vertical.len(), lateral.len()), (1, 2), "{vertical:?} {lateral:?}");
        for (a, b) in vertical.iter().chain(&lateral).zip(vertical_fine.iter().chain(&lateral_fine)) {
            assert!((a - b).abs() < 0.005 * b, "section mesh not converged: {a} vs {b}");
        }
        assert!((vertical[0] - vertical_theory).abs() < 0.01 * vertical_theory);
        assert!(uncoupled > 1.08 * lateral[0], "uncoupled beam {uncoupled} vs solid {}", lateral[0]);
        assert!((coupled[0] - lateral[0]).abs() < 0.03 * lateral[0], "Vlasov {} vs solid {}", coupled[0], lateral[0]);
        assert!((coupled[1] - lateral[1]).abs() < 0.1 * lateral[1], "Vlasov {} vs solid {}", coupled[1], lateral[1]);
    }
}
