//! One scenario's whole analysis, in the paper's order: the model and its
//! static contact forces, the tied frictionless normal modes, the modal
//! friction coupling; then any number of complex solves for new friction or
//! damping parameters, which reuse everything before them.

pub mod band;
pub mod basis;
pub mod cache;
pub mod damped_bases;
pub mod friction;
pub mod normal_modes;
pub mod stability;
pub mod threshold;
pub mod timings;
pub mod two_dof;

use faer::{c64, Col};

use band::{Band, BandError};
use serde::Serialize;

use crate::solver::analysis::friction::ComplexError;
use crate::solver::analysis::normal_modes::{ModesError, NormalModeAnalysis, TiedSystem};
use crate::solver::analysis::stability::{
    ComplexEigenvalue, ComplexMode, EigenMethod, OutsideBand, SolveParameters, Stability,
};
use crate::solver::analysis::timings::Timings;
use crate::solver::model::statics::StaticContactForces;
use crate::solver::model::{EnergyShares, Model, ModelError};
use crate::solver::numerics::eigen::ComponentCache;
use crate::solver::scenario::Scenario;

/// Which eigenvalues of a solve get their complex mode shapes on the model
/// (an expansion of the modal vector to every DOF each).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shapes {
    None,
    /// The modes with ζ below this threshold.
    Unstable(f64),
    All,
}

#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Modes(#[from] ModesError),
    #[error(transparent)]
    Complex(#[from] ComplexError),
    #[error("band {0}")]
    Band(#[from] BandError),
}

/// The result of one complex solve.
#[derive(Clone, Debug, Serialize)]
pub struct ComplexSolution {
    pub parameters: SolveParameters,
    /// Frequency band of the eigenvalues.
    pub band: Band,
    /// Every eigenvalue in the band, most unstable first.
    pub eigenvalues: Vec<ComplexEigenvalue>,
    /// What the band left out (growing roots above all).
    pub outside: OutsideBand,
    /// The static state the solve linearised about, at its μ.
    pub statics: StaticContactForces,
    /// Per eigenvalue (same order): where its kinetic energy sits.
    pub locations: Vec<EnergyShares>,
    /// Per eigenvalue (same order): its right eigenvector in the projection
    /// basis' coordinates, unit 2-norm (unit kinetic energy). Compare two
    /// solves of one `Analysis` with `stability::mac`.
    #[serde(skip)]
    pub modal: Vec<Col<c64>>,
    /// The modes whose shapes were asked for, in the order of `eigenvalues`.
    #[serde(skip)]
    pub modes: Vec<ComplexMode>,
    /// Size of the projection basis (normal modes and static corrections).
    pub projected_on: usize,
    /// How the eigenvalues were found.
    pub method: EigenMethod,
    /// How many eigenvectors the damped secular path recomputed by inverse
    /// iteration (its own missed the backward-error check).
    pub inverse_iterations: usize,
}

/// Everything of a scenario that friction and damping do not change.
pub struct Analysis {
    pub model: Model,
    pub tied: TiedSystem,
    pub normal: NormalModeAnalysis,
    pub stability: Stability,
}

impl Analysis {
    /// The model, tied normal modes and modal friction of `scenario`.
    pub fn run(scenario: &Scenario) -> Result<Self, AnalysisError> {
        Self::run_timed(scenario, None, &mut Timings::default())
    }

    /// [`run`](Self::run), reusing the interior bases that `components` keeps (and keeping
    /// this one's there), with each stage timed into `timings`.
    pub fn run_timed(
        scenario: &Scenario,
        components: Option<&ComponentCache>,
        timings: &mut Timings,
    ) -> Result<Self, AnalysisError> {
        let model = timings.time("assembly", || Model::build(scenario))?;
        let tied = timings.time("contact ties", || TiedSystem::new(&model)).map_err(ModesError::from)?;
        let normal = NormalModeAnalysis::run(&model, &tied, components, timings)?;
        let stability =
            timings.time("modal friction", || Stability::new(&model, &tied, &normal)).map_err(ModesError::from)?;
        Ok(Analysis { model, tied, normal, stability })
    }

    /// The complex eigenvalues in `band` and the selected mode shapes.
    pub fn solve(
        &self,
        parameters: &SolveParameters,
        band: Band,
        shapes: Shapes,
    ) -> Result<ComplexSolution, AnalysisError> {
        self.solve_timed(parameters, band, shapes, &mut Timings::default())
    }

    /// [`solve`](Self::solve), with each stage timed into `timings`.
    pub fn solve_timed(
        &self,
        parameters: &SolveParameters,
        band: Band,
        shapes: Shapes,
        timings: &mut Timings,
    ) -> Result<ComplexSolution, AnalysisError> {
        let stage = match self.stability.needs_dense_step(parameters) {
            true => "complex eigenpairs (dense step: new dampers)",
            false => "complex eigenpairs",
        };
        let found = timings.time(stage, || self.stability.eigenpairs(parameters, band))?;
        let (eigenvalues, modal): (Vec<ComplexEigenvalue>, Vec<Col<c64>>) = found.pairs.into_iter().unzip();
        let locations = timings.time("mode locations", || self.stability.locations(&modal));
        let wanted = |e: &ComplexEigenvalue| match shapes {
            Shapes::None => false,
            Shapes::Unstable(zeta) => e.damping_ratio < zeta,
            Shapes::All => true,
        };
        let modes = timings.time("mode shapes", || {
            let chosen: Vec<(&ComplexEigenvalue, &Col<c64>)> =
                eigenvalues.iter().zip(&modal).filter(|(e, _)| wanted(e)).collect();
            self.stability.expand_all(&self.model, &self.tied, parameters, &chosen)
        })?;
        Ok(ComplexSolution {
            parameters: *parameters,
            band,
            eigenvalues,
            outside: found.outside,
            statics: found.statics,
            locations,
            modal,
            modes,
            projected_on: self.stability.basis_size(),
            method: found.method,
            inverse_iterations: found.inverse_iterations,
        })
    }
}
