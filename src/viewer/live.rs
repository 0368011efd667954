//! The viewer's three background jobs on the real solver: the complex solve
//! of the edited scenario (reusing the normal modes while only friction or
//! damping change), the shape of the selected mode, and the μ sweep.

use std::sync::Arc;

use crate::render::mesh::SceneGeometry;
use crate::solver::analysis::{Analysis, ComplexSolution, Shapes};
use crate::solver::scenario::Scenario;
use crate::solver::stability::{ComplexEigenvalue, ComplexMode, SolveParameters};
use crate::solver::timings::Timings;

use super::solver_thread::{Backend, Busy, Job};

/// A scenario's analysis (normal modes and modal friction) with its drawable
/// geometry: everything a friction or damping change keeps.
pub struct Structure {
    pub analysis: Analysis,
    pub geometry: SceneGeometry,
}

/// Solve the edited scenario in `band` (Hz).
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

/// The solve job: keeps the last structure and rebuilds it only when a
/// value other than friction or damping changed.
#[derive(Default)]
pub struct SolveBackend {
    current: Option<(Scenario, Arc<Structure>)>,
}

/// The scenario without the values a re-solve may change: two scenarios
/// with the same structure share their normal modes.
fn structure_key(scenario: &Scenario) -> Scenario {
    let mut s = scenario.clone();
    s.friction.mu = 0.0;
    s.friction.velocity.enabled = false;
    s.friction.velocity.mu_static = 0.0;
    s.friction.velocity.mu_kinetic = 0.0;
    s.friction.velocity.decay = 0.0;
    s.sleeper.c_v = 0.0;
    s.sleeper.c_l = 0.0;
    s.suspension.c_vertical = 0.0;
    s.suspension.c_lateral = 0.0;
    s.suspension.c_longitudinal = 0.0;
    s
}

impl Backend for SolveBackend {
    type Request = SolveRequest;
    type Output = LiveSolution;

    fn run(&mut self, request: &SolveRequest, job: &Job) -> Result<LiveSolution, String> {
        let scenario = &request.scenario;
        scenario.validate().map_err(|e| e.to_string())?;
        let (lo, hi) = request.band;
        if !(lo >= 0.0 && lo < hi && hi <= scenario.analysis.cutoff_hz) {
            return Err(format!(
                "band {lo}:{hi} Hz must have 0 <= min < max <= the mode cutoff {} Hz",
                scenario.analysis.cutoff_hz
            ));
        }
        let key = structure_key(scenario);
        let reuse = self.current.as_ref().filter(|(k, _)| *k == key).map(|(_, s)| Arc::clone(s));
        let rebuilt = reuse.is_none();
        let structure = match reuse {
            Some(s) => s,
            None => {
                // Drop the old model first: two full models need twice the memory.
                self.current = None;
                let mut timings = Timings::observed(job.stage_reporter());
                let analysis = Analysis::run(scenario, &mut timings).map_err(|e| e.to_string())?;
                let geometry = SceneGeometry::new(&analysis.model);
                let s = Arc::new(Structure { analysis, geometry });
                self.current = Some((key, Arc::clone(&s)));
                s
            }
        };
        let parameters = SolveParameters::from_scenario(scenario);
        let solution = structure
            .analysis
            .solve(&parameters, request.band, Shapes::None, &mut Timings::observed(job.stage_reporter()))
            .map_err(|e| e.to_string())?;
        Ok(LiveSolution { structure, scenario: scenario.clone(), parameters, solution, rebuilt })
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
    pub band: (f64, f64),
    pub mus: Vec<f64>,
}

/// One μ step of a sweep: the eigenvalues in the band.
pub struct SweepPoint {
    pub mu: f64,
    pub eigenvalues: Vec<ComplexEigenvalue>,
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
            job.set_stage(&format!("μ sweep {}/{}", k + 1, r.mus.len()));
            let parameters = SolveParameters { mu, ..r.parameters };
            let eigenvalues =
                r.structure.analysis.stability.eigenvalues(&parameters, r.band).map_err(|e| format!("μ = {mu}: {e}"))?;
            points.push(SweepPoint { mu, eigenvalues });
        }
        Ok(points)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn friction_and_damping_keep_the_structure_stiffness_does_not() {
        let base = Scenario::from_toml_str(include_str!("../../assets/curved-r300.toml"), "curved", &[]).unwrap();
        let with = |set: &str| Scenario::from_toml_str(include_str!("../../assets/curved-r300.toml"), "curved", &[set.into()]).unwrap();
        for same in ["friction.mu=0.6", "sleeper.c_l=1000", "friction.velocity.enabled=true", "suspension.c_vertical=5"] {
            assert_eq!(structure_key(&with(same)), structure_key(&base), "{same}");
        }
        for changed in ["sleeper.k_v=40e6", "vehicle.speed_kmh=50", "analysis.cutoff_hz=2000"] {
            assert_ne!(structure_key(&with(changed)), structure_key(&base), "{changed}");
        }
    }
}
