//! The whole finite element model of a scenario: the solid wheelset on its
//! primary suspension, two canted Timoshenko-beam rails on sleeper supports,
//! and the two wheel–rail contact pairs, with the static contact forces.

pub mod assembly;
pub mod constraints;
pub mod contact;
pub mod contact_patch;
pub mod elements;
pub mod rail_solid;
pub mod section;
pub mod section_mesh;
pub mod section_warping;
pub mod size;
pub mod statics;
pub mod track;
#[cfg(test)]
mod verification;
pub mod wheelset;

use glam::{DVec2, DVec3};
use serde::Serialize;

use crate::solver::model::assembly::{Assembler, DamperGroup, Dampers, GlobalMatrices, GroundSpring};
use crate::solver::model::constraints::LinearConstraint;
use crate::solver::model::contact::{contact_frame, ContactFrame, Side};
use crate::solver::model::contact_patch::ContactCurvatures;
use crate::solver::model::elements::beam::{timoshenko_element, BeamSection};
use crate::solver::model::section::RailProfile;
use crate::solver::model::statics::StaticProblem;
use crate::solver::model::track::{RailFrame, RailLayout};
use crate::solver::model::wheelset::{build_wheelset, MeshControls, WheelsetGeometry, WheelsetMesh};
use crate::solver::scenario::Scenario;

/// Which body a node belongs to, for the kinetic-energy shares of a mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Part {
    Wheelset,
    HighRail,
    LowRail,
}

impl Part {
    pub const ALL: [Part; 3] = [Part::HighRail, Part::LowRail, Part::Wheelset];

    pub fn index(self) -> usize {
        match self {
            Part::HighRail => 0,
            Part::LowRail => 1,
            Part::Wheelset => 2,
        }
    }

    fn rail(side: Side) -> Part {
        match side {
            Side::Left => Part::HighRail,
            Side::Right => Part::LowRail,
        }
    }
}

/// Where a mode's kinetic energy sits: the shares of the high rail, the low
/// rail and the wheelset, summing to 1.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyShares {
    pub high_rail: f64,
    pub low_rail: f64,
    pub wheelset: f64,
}

impl EnergyShares {
    /// From the two rails' shares; the wheelset has the rest.
    pub fn from_rails(high_rail: f64, low_rail: f64) -> EnergyShares {
        EnergyShares { high_rail, low_rail, wheelset: (1.0 - high_rail - low_rail).max(0.0) }
    }

    pub fn of(&self, part: Part) -> f64 {
        match part {
            Part::HighRail => self.high_rail,
            Part::LowRail => self.low_rail,
            Part::Wheelset => self.wheelset,
        }
    }

    /// In [`Part::ALL`] order.
    pub fn to_array(self) -> [f64; 3] {
        Part::ALL.map(|p| self.of(p))
    }
}

/// As `[high rail, low rail, wheelset]`, the form the JSON outputs have always had.
impl Serialize for EnergyShares {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.to_array().serialize(s)
    }
}

/// One wheel–rail contact: a wheel-surface node coincident with a point of
/// the rail head, held to the rail's beam node by a rigid offset.
#[derive(Clone, Debug, Serialize)]
pub struct ContactPair {
    pub side: Side,
    pub frame: ContactFrame,
    /// Global position of the (coincident) contact points, m.
    pub point: DVec3,
    pub wheel_node: usize,
    pub rail_node: usize,
    /// From the rail's beam axis to the contact point, m.
    pub rail_offset: DVec3,
}

/// A spring–damper to ground acting along a global axis on a point carried
/// rigidly by a model node at `offset` from it (zero for a solid node): a
/// share of a sleeper pad or of a journal's suspension. Kept with the model
/// so that exports write exactly what was assembled.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundSupport {
    pub node: usize,
    pub offset: DVec3,
    /// 0, 1, 2 for x, y, z.
    pub axis: usize,
    pub stiffness: f64,
    /// The damping at the scenario's coefficients, N s/m ...
    pub damping: f64,
    /// ... and per unit of its group's coefficient.
    pub damping_share: f64,
    pub group: DamperGroup,
    pub kind: SupportKind,
}

/// Which support a ground spring belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SupportKind {
    Suspension,
    Sleeper(Side),
}

/// A rail as the model holds it: its nodes (global indices, in x order), its
/// canted frame and the beam axis (centroid line) position at x = 0.
#[derive(Clone, Debug)]
pub struct Rail {
    pub side: Side,
    pub frame: RailFrame,
    pub axis_origin: DVec3,
    pub nodes: Vec<usize>,
    /// Centroid of the profile in its own (y′, z′) coordinates, where the
    /// beam axis runs (kept for drawing the profile on the axis).
    pub profile_centroid: DVec2,
}

#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct ModelCounts {
    pub nodes: usize,
    pub dofs: usize,
    pub hex20: usize,
    pub wedge15: usize,
    pub beams: usize,
    /// Discrete spring–dampers to ground (sleeper and suspension), one per
    /// node and direction.
    pub ground_springs: usize,
}

/// The assembled model.
pub struct Model {
    pub scenario: Scenario,
    pub positions: Vec<DVec3>,
    pub part: Vec<Part>,
    /// First global DOF of each node; solid nodes have 3, beam nodes 6.
    pub first_dof: Vec<usize>,
    pub ndof: usize,
    pub matrices: GlobalMatrices,
    /// DOFs held at zero: the translations of the rail ends (hinged).
    pub fixed_dofs: Vec<usize>,
    pub contacts: [ContactPair; 2],
    /// The static step, solved at the μ of each solve (the forces belong to
    /// a μ, not to the model).
    pub static_problem: StaticProblem,
    /// Every spring–damper to ground, as assembled.
    pub supports: Vec<GroundSupport>,
    pub wheelset: WheelsetMesh,
    pub rails: [Rail; 2],
    pub profile: RailProfile,
    pub counts: ModelCounts,
}

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{0}")]
    Contact(#[from] crate::solver::model::contact::ContactError),
    #[error("rail profile: {0}")]
    Section(#[from] crate::solver::model::section::SectionError),
    #[error("wheelset: {0}")]
    Wheelset(#[from] crate::solver::model::wheelset::WheelsetError),
    #[error("solid element: {0}")]
    Solid(#[from] crate::solver::model::elements::solid::SolidError),
    #[error("rail beam element: {0}")]
    Beam(#[from] crate::solver::model::elements::beam::BeamError),
    #[error("{0}")]
    Size(#[from] crate::solver::model::size::SizeError),
}

/// The shipped wheelset with the scenario's journal span.
fn wheelset_geometry(scenario: &Scenario) -> Result<WheelsetGeometry, ModelError> {
    let mut dimensions = WheelsetGeometry::default_freight()?.dimensions().clone();
    dimensions.axle.journal_centre_span = scenario.suspension.journal_span;
    Ok(WheelsetGeometry::from_dimensions(dimensions)?)
}

/// The wheels' contact points [left, right]: where the wheel profile's slope
/// equals tan δ, at the bottom of each wheel.
pub fn wheel_contact_points(scenario: &Scenario) -> Result<[DVec3; 2], ModelError> {
    let geometry = wheelset_geometry(scenario)?;
    let angles = [scenario.contact.left_deg.to_radians(), scenario.contact.right_deg.to_radians()];
    Ok([geometry.contact_point(Side::Left, angles[0])?, geometry.contact_point(Side::Right, angles[1])?])
}

/// Angle of each rail's contact normal from its profile's z′ towards +y′
/// [left, right]: the contact angle less the cant (the profile is symmetric: a
/// negative angle is the mirror point).
fn rail_normal_angles(scenario: &Scenario) -> [f64; 2] {
    let cant = RailFrame::cant_angle(scenario.track.rail_cant);
    [cant - scenario.contact.left_deg.to_radians(), scenario.contact.right_deg.to_radians() - cant]
}

/// The surfaces' curvatures at the two contacts [left, right], for the Hertz
/// patch: the wheel's rolling radius and profile arc, the rail head's arc.
pub fn contact_curvatures(scenario: &Scenario) -> Result<[ContactCurvatures; 2], ModelError> {
    let geometry = wheelset_geometry(scenario)?;
    let profile = RailProfile::chn60()?;
    let rail = rail_normal_angles(scenario);
    let deltas = [scenario.contact.left_deg.to_radians(), scenario.contact.right_deg.to_radians()];
    let [left, right] = Side::BOTH.map(|side| -> Result<ContactCurvatures, ModelError> {
        let wheel = geometry.contact_profile_point(deltas[side.index()])?;
        Ok(ContactCurvatures {
            rolling_radius: wheel.radius,
            wheel_profile_curvature: wheel.profile_curvature,
            rail_head_curvature: profile.head_curvature(rail[side.index()].abs())?,
        })
    });
    Ok([left?, right?])
}

/// The static step of a scenario, without meshing anything.
pub fn static_problem(scenario: &Scenario) -> Result<StaticProblem, ModelError> {
    let frames = [contact_frame(scenario, Side::Left)?, contact_frame(scenario, Side::Right)?];
    Ok(StaticProblem::new(scenario, frames, wheel_contact_points(scenario)?))
}

impl Model {
    pub fn build(scenario: &Scenario) -> Result<Model, ModelError> {
        if !scenario.allow_large {
            size::ModelSize::estimate(scenario).check(scenario, size::available_memory())?;
        }
        let profile = RailProfile::chn60()?;
        let section = profile.properties()?;
        let frames = [contact_frame(scenario, Side::Left)?, contact_frame(scenario, Side::Right)?];
        let geometry = wheelset_geometry(scenario)?;
        let wheel_points = wheel_contact_points(scenario)?;
        let controls = MeshControls {
            circumferential_divisions: scenario.mesh.wheel_circumferential_divisions,
            element_size: scenario.mesh.wheel_element_size,
            ..MeshControls::default()
        };
        let wheelset = build_wheelset(&geometry, &controls, [wheel_points[0].y, wheel_points[1].y])?;

        let mut positions = wheelset.mesh.nodes.clone();
        let mut part = vec![Part::Wheelset; positions.len()];
        let mut first_dof: Vec<usize> = (0..positions.len()).map(|i| 3 * i).collect();
        let mut ndof = 3 * positions.len();

        // Rails: each is placed so that its head point with the contact normal
        // coincides with the wheel's contact point (the wheelset's lateral
        // shift in the curve is in the contact positions).
        let layout = RailLayout::new(scenario);
        let rail_angles = rail_normal_angles(scenario);
        let mut rail_models = Vec::new();
        let mut contact_offsets = Vec::new();
        for side in Side::BOTH {
            let frame = RailFrame::canted(side, scenario.track.rail_cant);
            let a = rail_angles[side.index()];
            let (p, _normal) = profile.head_contact_point(a.abs())?;
            let p = DVec2::new(a.signum() * p.x, p.y);
            let offset = frame.to_global(p - section.centroid);
            let axis_origin = wheel_points[side.index()] - offset;
            let nodes: Vec<usize> = (0..layout.node_x.len()).map(|i| positions.len() + i).collect();
            for &x in &layout.node_x {
                positions.push(axis_origin + DVec3::X * x);
                part.push(Part::rail(side));
                first_dof.push(ndof);
                ndof += 6;
            }
            contact_offsets.push(offset);
            rail_models.push(Rail { side, frame, axis_origin, nodes, profile_centroid: section.centroid });
        }
        let rails: [Rail; 2] = rail_models.try_into().expect("one rail per side");

        let mut assembler = Assembler::new(ndof);
        let mut counts = ModelCounts { nodes: positions.len(), dofs: ndof, ..Default::default() };
        let material = scenario.material;

        assembler.add_solid_mesh(&wheelset.mesh, &material)?;
        counts.hex20 = wheelset.mesh.hex20.len();
        counts.wedge15 = wheelset.mesh.wedge15.len();

        // Rails.
        let beam_section = BeamSection {
            area: section.area,
            i_vertical: section.i_vertical,
            i_lateral: section.i_lateral,
            torsion_constant: section.torsion_constant,
            polar_inertia: section.i_vertical + section.i_lateral,
            shear_coefficient_vertical: section.shear_coefficient_vertical,
            shear_coefficient_lateral: section.shear_coefficient_lateral,
        };
        let beam_dofs = |n: usize| -> Vec<usize> { (first_dof[n]..first_dof[n] + 6).collect() };
        let dampers = Dampers::from_scenario(scenario);
        let mut supports = Vec::new();
        let mut fixed_dofs = Vec::new();
        for rail in &rails {
            for pair in rail.nodes.windows(2) {
                let el = timoshenko_element(
                    positions[pair[0]],
                    positions[pair[1]],
                    rail.frame.lateral,
                    &beam_section,
                    &material,
                )?;
                let dofs: Vec<usize> = pair.iter().flat_map(|&n| beam_dofs(n)).collect();
                assembler.add_element(&dofs, &el.stiffness, &el.mass);
                counts.beams += 1;
            }
            for end in [rail.nodes[0], *rail.nodes.last().expect("a rail has nodes")] {
                fixed_dofs.extend((0..3).map(|d| first_dof[end] + d));
            }
            // Sleeper supports: each support's totals shared by the rail nodes
            // on the sleeper, acting on the foot bottom through rigid offsets
            // from the beam axis. The lateral spring acts at the foot centre;
            // the vertical one is spread over the foot's bearing width b like
            // a uniform pad, which two points at ±b/(2√3) reproduce exactly in
            // force and roll moment (k b²/12). A single central vertical spring
            // would leave the rail free to rock about its foot, resisted only
            // by its torsional stiffness.
            let foot_z = profile.foot_bottom();
            let half = profile.foot_bearing_width() / (2.0 * 3f64.sqrt());
            let at_foot = |y: f64| rail.frame.to_global(DVec2::new(y, foot_z) - section.centroid);
            let sl = &scenario.sleeper;
            let springs = [
                (at_foot(0.0), 1, sl.k_l, 1.0, DamperGroup::SleeperLateral),
                (at_foot(-half), 2, sl.k_v / 2.0, 0.5, DamperGroup::SleeperVertical),
                (at_foot(half), 2, sl.k_v / 2.0, 0.5, DamperGroup::SleeperVertical),
            ];
            for support in &layout.supports {
                let share = 1.0 / support.nodes.len() as f64;
                for &i in &support.nodes {
                    for &(offset, axis, k, c, group) in &springs {
                        supports.push(GroundSupport {
                            node: rail.nodes[i],
                            offset,
                            axis,
                            stiffness: k * share,
                            damping: c * share * dampers[group],
                            damping_share: c * share,
                            group,
                            kind: SupportKind::Sleeper(rail.side),
                        });
                    }
                }
            }
        }

        // Primary suspension: each journal's spring–dampers to the fixed bogie
        // frame, shared by the nodes on the axle axis inside the journal.
        let su = &scenario.suspension;
        for nodes in &wheelset.journal_axis_nodes {
            let share = 1.0 / nodes.len() as f64;
            for &node in nodes {
                for (axis, k, group) in [
                    (0, su.k_longitudinal, DamperGroup::SuspensionLongitudinal),
                    (1, su.k_lateral, DamperGroup::SuspensionLateral),
                    (2, su.k_vertical, DamperGroup::SuspensionVertical),
                ] {
                    supports.push(GroundSupport {
                        node,
                        offset: DVec3::ZERO,
                        axis,
                        stiffness: k * share,
                        damping: share * dampers[group],
                        damping_share: share,
                        group,
                        kind: SupportKind::Suspension,
                    });
                }
            }
        }
        for s in &supports {
            let direction = DVec3::AXES[s.axis];
            let (dofs, weights): (Vec<usize>, Vec<f64>) = if part[s.node] == Part::Wheelset {
                ((first_dof[s.node]..first_dof[s.node] + 3).collect(), direction.to_array().to_vec())
            } else {
                (beam_dofs(s.node), offset_weights(s.offset, direction).to_vec())
            };
            assembler.add_ground_spring(GroundSpring {
                dofs: &dofs,
                weights: &weights,
                stiffness: s.stiffness,
                damping: s.damping_share,
                group: s.group,
            });
        }
        counts.ground_springs = supports.len();

        let contacts = Side::BOTH.map(|side| {
            let i = side.index();
            ContactPair {
                side,
                frame: frames[i],
                point: wheel_points[i],
                wheel_node: wheelset.contact_nodes[i],
                rail_node: rails[i].nodes[layout.middle_node()],
                rail_offset: contact_offsets[i],
            }
        });
        let static_problem = StaticProblem::new(scenario, frames, wheel_points);

        Ok(Model {
            scenario: scenario.clone(),
            positions,
            part,
            first_dof,
            ndof,
            matrices: assembler.finish(dampers),
            fixed_dofs,
            contacts,
            static_problem,
            supports,
            wheelset,
            rails,
            profile,
            counts,
        })
    }

    /// DOFs and weights of d · (u_wheel − u_rail) at a contact, the rail
    /// point carried by the rigid offset: u_p = u + θ × r, so
    /// d · u_p = d · u + (r × d) · θ.
    pub fn relative_displacement(&self, contact: &ContactPair, d: DVec3) -> LinearConstraint {
        let w = self.first_dof[contact.wheel_node];
        let r = self.first_dof[contact.rail_node];
        let rail = offset_weights(contact.rail_offset, d);
        LinearConstraint {
            dofs: (w..w + 3).chain(r..r + 6).collect(),
            weights: d.to_array().into_iter().chain(rail.iter().map(|g| -g)).collect(),
        }
    }

    /// The ties of the frictionless system: normal gap zero at each contact.
    pub fn contact_ties(&self) -> Vec<LinearConstraint> {
        self.contacts.iter().map(|c| self.relative_displacement(c, c.frame.normal)).collect()
    }

    /// Which part each DOF belongs to.
    pub fn dof_parts(&self) -> Vec<Part> {
        let mut out = Vec::with_capacity(self.ndof);
        for (n, &p) in self.part.iter().enumerate() {
            let count = if p == Part::Wheelset { 3 } else { 6 };
            debug_assert_eq!(self.first_dof[n], out.len());
            out.extend(std::iter::repeat_n(p, count));
        }
        out
    }
}

/// Weights g = [d, r × d] of the component along `d` of a point on a rigid
/// offset `r` from a beam node, over the node's (u, θ).
fn offset_weights(r: DVec3, d: DVec3) -> [f64; 6] {
    let m = r.cross(d);
    [d.x, d.y, d.z, m.x, m.y, m.z]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Geometry of the default curved model, checked by hand: each rail's
    /// profile normal at the contact, carried into global axes by the canted
    /// frame, is the contact normal from δ; the wheel and rail contact points
    /// coincide; the rails stand about a standard gauge apart with their feet
    /// below the heads; the tie weights are the normal's components.
    #[test]
    fn contact_geometry_is_consistent() {
        let s = Scenario::from_toml_str(
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300.toml")),
            "c",
            &[],
        )
        .unwrap();
        let model = Model::build(&s).unwrap();
        for (contact, rail) in model.contacts.iter().zip(&model.rails) {
            let beta = RailFrame::cant_angle(s.track.rail_cant);
            let delta = [s.contact.left_deg, s.contact.right_deg][contact.side.index()].to_radians();
            let a = match contact.side {
                Side::Left => beta - delta,
                Side::Right => delta - beta,
            };
            let normal = a.sin() * rail.frame.lateral + a.cos() * rail.frame.vertical;
            assert!((normal - contact.frame.normal).length() < 1e-12, "{:?}", contact.side);
            let rail_point = model.positions[contact.rail_node] + contact.rail_offset;
            assert!((rail_point - model.positions[contact.wheel_node]).length() < 1e-9);
            assert!((rail_point - contact.point).length() < 1e-9);
            assert!(rail.axis_origin.z < contact.point.z - 0.05, "rail axis below the head");
        }
        let gauge = model.rails[0].axis_origin.y - model.rails[1].axis_origin.y;
        assert!((gauge - 1.5).abs() < 0.05, "rail centre lines {gauge} m apart");
        let tie = &model.contact_ties()[0];
        assert_eq!(&tie.weights[..3], &model.contacts[0].frame.normal.to_array());
    }
}
