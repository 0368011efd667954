//! One scenario's whole analysis, in the paper's order: the model and its
//! static contact forces, the tied frictionless normal modes, the modal
//! friction coupling; then any number of complex solves for new friction or
//! damping parameters, which reuse everything before them.

use faer::{c64, Col};
use serde::Serialize;

use super::complex::ComplexError;
use super::model::{Model, ModelError};
use super::modes::{ModesError, NormalModeAnalysis, TiedSystem};
use super::scenario::Scenario;
use super::stability::{ComplexEigenvalue, ComplexMode, EigenMethod, SolveParameters, Stability};
use super::timings::Timings;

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
    #[error("{0}")]
    Model(#[from] ModelError),
    #[error("{0}")]
    Modes(#[from] ModesError),
    #[error("{0}")]
    Complex(#[from] ComplexError),
}

/// The result of one complex solve.
#[derive(Clone, Debug, Serialize)]
pub struct ComplexSolution {
    pub parameters: SolveParameters,
    /// Frequency band of the eigenvalues, Hz.
    pub band: (f64, f64),
    /// Every eigenvalue in the band, most unstable first.
    pub eigenvalues: Vec<ComplexEigenvalue>,
    /// Per eigenvalue (same order): share of its kinetic energy in [high
    /// rail, low rail, wheelset] (`Part::ALL` order), summing to 1.
    pub locations: Vec<[f64; 3]>,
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
}

/// Everything of a scenario that friction and damping do not change.
pub struct Analysis {
    pub model: Model,
    pub tied: TiedSystem,
    pub normal: NormalModeAnalysis,
    pub stability: Stability,
}

impl Analysis {
    pub fn run(scenario: &Scenario, timings: &mut Timings) -> Result<Self, AnalysisError> {
        let model = timings.time("assembly", || Model::build(scenario))?;
        let tied = timings.time("contact ties", || TiedSystem::new(&model)).map_err(ModesError::from)?;
        let normal = NormalModeAnalysis::run(&model, &tied, timings)?;
        let stability = timings.time("modal friction", || Stability::new(&model, &tied, &normal)).map_err(ModesError::from)?;
        Ok(Analysis { model, tied, normal, stability })
    }

    /// The complex eigenvalues in `band` (Hz) and the selected mode shapes.
    pub fn solve(
        &self,
        parameters: &SolveParameters,
        band: (f64, f64),
        shapes: Shapes,
        timings: &mut Timings,
    ) -> Result<ComplexSolution, AnalysisError> {
        let found = timings.time("complex eigenpairs", || self.stability.eigenpairs(parameters, band))?;
        let (eigenvalues, modal): (Vec<ComplexEigenvalue>, Vec<Col<c64>>) = found.pairs.into_iter().unzip();
        let locations = timings.time("mode locations", || self.stability.locations(&modal));
        let wanted = |e: &ComplexEigenvalue| match shapes {
            Shapes::None => false,
            Shapes::Unstable(zeta) => e.damping_ratio < zeta,
            Shapes::All => true,
        };
        let modes = timings.time("mode shapes", || {
            let chosen: Vec<(&ComplexEigenvalue, &Col<c64>)> = eigenvalues.iter().zip(&modal).filter(|(e, _)| wanted(e)).collect();
            self.stability.expand_all(&self.model, &self.tied, parameters, &chosen)
        })?;
        Ok(ComplexSolution {
            parameters: *parameters,
            band,
            eigenvalues,
            locations,
            modal,
            modes,
            projected_on: self.stability.basis_size(),
            method: found.method,
        })
    }
}
