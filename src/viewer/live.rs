//! The viewer's three background jobs on the real solver: the complex solve
//! of the edited scenario (reusing the normal modes while only friction or
//! damping change), the shape of the selected mode, and the μ sweep.

use std::sync::Arc;

use crate::render::surface::SceneGeometry;
use crate::solver::analysis::band::Band;
use crate::solver::analysis::cache::AnalysisCache;
use crate::solver::analysis::friction::ComplexError;
use crate::solver::analysis::stability::{ComplexEigenvalue, ComplexMode, SolveParameters};
use crate::solver::analysis::timings::Timings;
use crate::solver::analysis::{Analysis, ComplexSolution, Shapes};
use crate::solver::scenario::Scenario;

use super::solver_thread::{Backend, Busy, Job};

/// A scenario's analysis (normal modes and modal friction) with its drawable
/// geometry: everything a friction or damping change keeps.
pub struct Structure {
    pub analysis: Arc<Analysis>,
    pub geometry: SceneGeometry,
}

/// Solve the edited scenario in `band` (Hz, as edited: checked by the solve).
#[derive(Clone, Debug)]
pub struct SolveRequest {
    pub scenario: Scenario,
    pub band: (f64, f64),
}

pub struct LiveSolution {
    pub structure: Arc<Structure>,
    pub scenario: Scenario,
    pub parameters: SolveParameters,
    pub solution: ComplexSolution,
    /// Whether the normal modes were recomputed for this request.
    pub rebuilt: bool,
}

/// The solve job: the library's analysis cache (one structure kept), and
/// the drawable geometry of the structure it holds.
pub struct SolveBackend {
    cache: AnalysisCache,
    current: Option<Arc<Structure>>,
}

impl Default for SolveBackend {
    fn default() -> Self {
        SolveBackend { cache: AnalysisCache::new(1), current: None }
    }
}

impl Backend for SolveBackend {
    type Request = SolveRequest;
    type Output = LiveSolution;

    fn run(&mut self, request: &SolveRequest, job: &Job) -> Result<LiveSolution, String> {
        let scenario = &request.scenario;
        scenario.validate().map_err(|e| e.to_string())?;
        let (lo, hi) = request.band;
        let band = Band::new(lo, hi)
            .and_then(|b| b.within_cutoff(scenario.analysis.cutoff_hz))
            .map_err(|e| format!("band {e}"))?;
        if !self.cache.holds(scenario) {
            // Drop the old model first: two full models need twice the memory.
            self.current = None;
        }
        let mut timings = Timings::observed(job.stage_reporter());
        let solved = self.cache.solve(scenario, band, Shapes::None, &mut timings).map_err(|e| e.to_string())?;
        let structure = match &self.current {
            Some(s) if Arc::ptr_eq(&s.analysis, &solved.analysis) => Arc::clone(s),
            _ => {
                let geometry = SceneGeometry::new(&solved.analysis.model);
                let s = Arc::new(Structure { analysis: solved.analysis, geometry });
                self.current = Some(Arc::clone(&s));
                s
            }
        };
        let parameters = solved.solution.parameters;
        Ok(LiveSolution {
            structure,
            scenario: scenario.clone(),
            parameters,
            solution: solved.solution,
            rebuilt: solved.rebuilt,
        })
    }
}

/// The complex shape of one eigenvalue of a solution, expanded to every DOF
/// from its modal vector.
pub struct ShapeRequest {
    pub structure: Arc<Structure>,
    pub parameters: SolveParameters,
    pub eigenvalue: ComplexEigenvalue,
    pub modal: faer::Col<faer::c64>,
}

pub struct ShapeBackend;

impl Backend for ShapeBackend {
    type Request = ShapeRequest;
    type Output = ComplexMode;

    fn run(&mut self, r: &ShapeRequest, _job: &Job) -> Result<ComplexMode, String> {
        let a = &r.structure.analysis;
        a.stability.expand(&a.model, &a.tied, &r.parameters, &r.eigenvalue, &r.modal).map_err(|e| e.to_string())
    }
}

/// ζ against μ for the modes in the band, the other parameters held.
pub struct SweepRequest {
    pub structure: Arc<Structure>,
    pub parameters: SolveParameters,
    pub band: Band,
    pub mus: Vec<f64>,
}

/// One μ step of a sweep: the eigenvalues in the band, or none where the
/// static state does not exist at that μ (a wheel lifts off; `no_state`
/// says which), so that the plot shows where the sweep has no answer.
pub struct SweepPoint {
    pub mu: f64,
    pub eigenvalues: Vec<ComplexEigenvalue>,
    pub no_state: Option<String>,
}

/// Runs the μ steps while the solve thread is idle: on a 2-core machine a
/// sweep running beside a re-solve would double the time to the new table.
pub struct SweepBackend {
    pub yield_to: Busy,
}

/// How often a paused sweep looks whether it may go on.
const PAUSE_POLL: std::time::Duration = std::time::Duration::from_millis(20);

impl Backend for SweepBackend {
    type Request = SweepRequest;
    type Output = Vec<SweepPoint>;

    /// Stops early, with no result, when a newer sweep is asked for.
    fn run(&mut self, r: &SweepRequest, job: &Job) -> Result<Vec<SweepPoint>, String> {
        let mut points = Vec::with_capacity(r.mus.len());
        for (k, &mu) in r.mus.iter().enumerate() {
            while self.yield_to.get() && !job.superseded() {
                job.set_stage("μ sweep paused while solving");
                std::thread::sleep(PAUSE_POLL);
            }
            if job.superseded() {
                return Err("superseded".into());
            }
            let stability = &r.structure.analysis.stability;
            if k == 0 && stability.needs_dense_step(&r.parameters) {
                // Every step shares the dampers: one base for all (built here,
                // between the solve thread's requests, at new dampers).
                job.set_stage("μ sweep: damped base (dense step)");
                stability.keep_damped_base(r.parameters.damping).map_err(|e| e.to_string())?;
            }
            job.set_stage(&format!("μ sweep {}/{}", k + 1, r.mus.len()));
            let parameters = SolveParameters { mu, ..r.parameters };
            match stability.eigenvalues(&parameters, r.band) {
                Ok(eigenvalues) => points.push(SweepPoint { mu, eigenvalues, no_state: None }),
                Err(ComplexError::Statics(e)) => {
                    points.push(SweepPoint { mu, eigenvalues: Vec::new(), no_state: Some(e.to_string()) })
                }
                Err(e) => return Err(format!("μ = {mu}: {e}")),
            }
        }
        Ok(points)
    }
}
