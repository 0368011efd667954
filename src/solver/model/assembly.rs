//! Global assembly: element and spring contributions gathered as triplets
//! into the sparse stiffness, mass and damping matrices of the whole model.

use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;
use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use crate::solver::model::elements::solid::{solid_element, SolidElementKind, SolidError};
use crate::solver::model::wheelset::SolidMesh;
use crate::solver::scenario::material::Material;
use crate::solver::scenario::Scenario;

/// The assembled, unconstrained matrices of the model (full symmetric storage).
#[derive(Clone, Debug)]
pub struct GlobalMatrices {
    pub stiffness: SparseColMat<usize, f64>,
    pub mass: SparseColMat<usize, f64>,
    pub damping: SparseColMat<usize, f64>,
    /// The damping per unit of each group's coefficient, in
    /// [`DamperGroup::ALL`] order: C = Σ_g c_g C_g. Kept apart so that the
    /// complex step can change any damper without new normal modes.
    pub damping_groups: [SparseColMat<usize, f64>; DamperGroup::COUNT],
}

/// The dampers by scenario coefficient: the sleeper pads' C_V and C_L, and
/// the primary suspension's vertical, lateral and longitudinal dampers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DamperGroup {
    SleeperVertical,
    SleeperLateral,
    SuspensionVertical,
    SuspensionLateral,
    SuspensionLongitudinal,
}

impl DamperGroup {
    pub const COUNT: usize = 5;
    pub const ALL: [DamperGroup; Self::COUNT] = [
        DamperGroup::SleeperVertical,
        DamperGroup::SleeperLateral,
        DamperGroup::SuspensionVertical,
        DamperGroup::SuspensionLateral,
        DamperGroup::SuspensionLongitudinal,
    ];

    pub fn index(self) -> usize {
        self as usize
    }

    /// The scenario key of the group's coefficient.
    pub fn key(self) -> &'static str {
        match self {
            DamperGroup::SleeperVertical => "sleeper.c_v",
            DamperGroup::SleeperLateral => "sleeper.c_l",
            DamperGroup::SuspensionVertical => "suspension.c_vertical",
            DamperGroup::SuspensionLateral => "suspension.c_lateral",
            DamperGroup::SuspensionLongitudinal => "suspension.c_longitudinal",
        }
    }
}

/// The coefficient of every damper group, N s/m: what a damping change
/// hands the complex step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Dampers([f64; DamperGroup::COUNT]);

impl Dampers {
    /// No damping at all.
    pub const NONE: Dampers = Dampers([0.0; DamperGroup::COUNT]);

    /// The scenario's sleeper and suspension damping.
    pub fn from_scenario(scenario: &Scenario) -> Dampers {
        let (sl, su) = (&scenario.sleeper, &scenario.suspension);
        let mut d = Dampers::NONE;
        for group in DamperGroup::ALL {
            d[group] = match group {
                DamperGroup::SleeperVertical => sl.c_v,
                DamperGroup::SleeperLateral => sl.c_l,
                DamperGroup::SuspensionVertical => su.c_vertical,
                DamperGroup::SuspensionLateral => su.c_lateral,
                DamperGroup::SuspensionLongitudinal => su.c_longitudinal,
            };
        }
        d
    }

    /// The coefficients in [`DamperGroup::ALL`] order.
    pub fn coefficients(&self) -> [f64; DamperGroup::COUNT] {
        self.0
    }

    /// Each group with its coefficient.
    pub fn iter(&self) -> impl Iterator<Item = (DamperGroup, f64)> + '_ {
        DamperGroup::ALL.into_iter().map(|g| (g, self[g]))
    }
}

impl std::ops::Index<DamperGroup> for Dampers {
    type Output = f64;
    fn index(&self, group: DamperGroup) -> &f64 {
        &self.0[group.index()]
    }
}

impl std::ops::IndexMut<DamperGroup> for Dampers {
    fn index_mut(&mut self, group: DamperGroup) -> &mut f64 {
        &mut self.0[group.index()]
    }
}

/// A discrete spring–damper to ground acting on one displacement component of
/// a point: the component is `g · u` over the DOFs `dofs` (for a point on a
/// rigid offset `r` from a beam node, `g = [d, r × d]` for direction `d`).
pub struct GroundSpring<'a> {
    pub dofs: &'a [usize],
    pub weights: &'a [f64],
    pub stiffness: f64,
    /// Damping per unit of the group's coefficient (the spring's share of a
    /// sleeper's or a journal's damper).
    pub damping: f64,
    pub group: DamperGroup,
}

/// Collects triplets; duplicates are summed when the matrices are built.
#[derive(Default)]
pub struct Assembler {
    ndof: usize,
    stiffness: Vec<Triplet<usize, usize, f64>>,
    mass: Vec<Triplet<usize, usize, f64>>,
    damping: [Vec<Triplet<usize, usize, f64>>; DamperGroup::COUNT],
}

impl Assembler {
    pub fn new(ndof: usize) -> Self {
        Assembler { ndof, ..Default::default() }
    }

    /// Adds an element's dense stiffness and mass on its global DOFs.
    pub fn add_element(&mut self, dofs: &[usize], stiffness: &Mat<f64>, mass: &Mat<f64>) {
        for (a, &i) in dofs.iter().enumerate() {
            for (b, &j) in dofs.iter().enumerate() {
                let (k, m) = (stiffness[(a, b)], mass[(a, b)]);
                if k != 0.0 {
                    self.stiffness.push(Triplet::new(i, j, k));
                }
                if m != 0.0 {
                    self.mass.push(Triplet::new(i, j, m));
                }
            }
        }
    }

    /// Adds every element of a solid mesh whose node i owns DOFs
    /// `first_dof` + 3i .. + 3 (element matrices in parallel, assembly serial).
    pub fn add_solid_mesh(
        &mut self,
        mesh: &SolidMesh,
        first_dof: usize,
        material: &Material,
    ) -> Result<(), SolidError> {
        let solids: Vec<(SolidElementKind, &[usize])> = mesh
            .hex20
            .iter()
            .map(|e| (SolidElementKind::Hex20, &e[..]))
            .chain(mesh.wedge15.iter().map(|e| (SolidElementKind::Wedge15, &e[..])))
            .collect();
        // In chunks, so that only a few hundred dense element matrices are
        // held at a time.
        for chunk in solids.chunks(256) {
            let elements = chunk
                .par_iter()
                .map(|(kind, nodes)| {
                    let coords: Vec<DVec3> = nodes.iter().map(|&n| mesh.nodes[n]).collect();
                    solid_element(*kind, &coords, material)
                })
                .collect::<Result<Vec<_>, _>>()?;
            for ((_, nodes), el) in chunk.iter().zip(&elements) {
                let dofs: Vec<usize> = nodes.iter().flat_map(|&n| (0..3).map(move |d| first_dof + 3 * n + d)).collect();
                self.add_element(&dofs, &el.stiffness, &el.mass);
            }
        }
        Ok(())
    }

    /// Adds k g gᵀ to K and c g gᵀ to C.
    pub fn add_ground_spring(&mut self, spring: GroundSpring) {
        for (&i, &gi) in spring.dofs.iter().zip(spring.weights) {
            for (&j, &gj) in spring.dofs.iter().zip(spring.weights) {
                let w = gi * gj;
                if w == 0.0 {
                    continue;
                }
                if spring.stiffness != 0.0 {
                    self.stiffness.push(Triplet::new(i, j, spring.stiffness * w));
                }
                if spring.damping != 0.0 {
                    self.damping[spring.group.index()].push(Triplet::new(i, j, spring.damping * w));
                }
            }
        }
    }

    /// The matrices, with C = Σ_g `coefficients[g]` C_g.
    pub fn finish(self, coefficients: Dampers) -> GlobalMatrices {
        let build = |t: &[Triplet<usize, usize, f64>]| {
            SparseColMat::try_new_from_triplets(self.ndof, self.ndof, t).expect("triplet indices are below ndof")
        };
        let total: Vec<_> = self
            .damping
            .iter()
            .zip(coefficients.coefficients())
            .flat_map(|(group, c)| {
                group.iter().filter(move |_| c != 0.0).map(move |t| Triplet::new(t.row, t.col, c * t.val))
            })
            .collect();
        // The two large sorts (millions of solid-element triplets each) on separate cores.
        let ((stiffness, mass), (damping, damping_groups)) = rayon::join(
            || rayon::join(|| build(&self.stiffness), || build(&self.mass)),
            || (build(&total), self.damping.each_ref().map(|g| build(g))),
        );
        GlobalMatrices { stiffness, mass, damping, damping_groups }
    }
}
