//! What the viewer is looking at: the scenario as loaded and as edited, the
//! three solver threads working on it, and what they answered. The panels
//! read a `Session`; only [`Session::apply`], [`Session::open`] and
//! [`Session::take_replies`] change it.

use std::sync::Arc;
use std::time::{Duration, Instant};

use eframe::egui;

use crate::solver::analysis::band::Band;
use crate::solver::analysis::stability::{ComplexEigenvalue, ComplexMode, SolveParameters};
use crate::solver::model::size::{available_memory, ModelSize};
use crate::solver::scenario::keys::StructureKey;
use crate::solver::scenario::Scenario;

use super::live::{
    LiveSolution, ShapeBackend, ShapeRequest, SolveBackend, SolveRequest, SweepBackend, SweepPoint, SweepRequest,
};
use super::solver_thread::{LatestReply, SolverThread};
use super::wake;

/// A change to the session. Edits only change the scenario; `Resolve` asks
/// for its solve (a structural slider edits while dragged and solves once
/// let go).
pub enum SessionAction {
    /// The edited scenario as the parameters panel left it.
    Edit(Box<Scenario>),
    /// The band being edited, Hz.
    Band((f64, f64)),
    /// Friction μ, the one parameter the teaching panel and the benchmark set.
    Mu(f64),
    Resolve,
    /// Shows the mode at this index into the solution's eigenvalues.
    Select(usize),
    /// Back to the scenario as loaded and the band given at start, solved.
    ResetToScenario,
    /// Solve the scenario that the size estimate refused, as `--force` does.
    Force,
}

/// μ values of the background sweep.
fn sweep_mus() -> Vec<f64> {
    (0..=40).map(|k| k as f64 * 0.02).collect()
}

/// One scenario being explored: its edits, its solves, the mode shown.
pub struct Session {
    /// The scenario as loaded (the reset target) and as edited.
    loaded: Scenario,
    pub edit: Scenario,
    /// The band being edited, and the one given at start (the reset target).
    pub band: (f64, f64),
    initial_band: (f64, f64),
    /// ζ below which a mode counts as unstable.
    pub zeta: f64,
    pub solves: SolverThread<SolveBackend>,
    shapes: SolverThread<ShapeBackend>,
    sweeps: SolverThread<SweepBackend>,
    pub solution: LatestReply<LiveSolution>,
    /// When each pending solve was asked for, to report latency.
    asked: Vec<(u64, Instant)>,
    /// Time from asking for the newest solution to its arrival.
    pub latency: Option<Duration>,
    /// The shape shown: (solution id, eigenvalue), and the mode.
    shape_key: Option<(u64, ComplexEigenvalue)>,
    pub shape: Option<ComplexMode>,
    shape_error: Option<String>,
    pub sweep: Option<Vec<SweepPoint>>,
    /// What the sweep was asked for: structure, parameters but μ, band.
    sweep_key: Option<(usize, SolveParameters, Band)>,
    /// Index into the solution's eigenvalues (most unstable first).
    pub selected: Option<usize>,
    /// Why the size estimate refused the edited scenario: nothing was
    /// solved, the last result stays, and the status bar offers to force it.
    pub refused: Option<String>,
    /// What the new model asked for last is estimated to cost (a structural
    /// change only: a μ or damper change reuses the normal modes).
    pub estimate: Option<String>,
}

/// What the 3D view has to follow after [`Session::take_replies`].
#[derive(Default)]
pub struct Changes {
    /// A new structure to show undeformed until its mode shape arrives.
    pub structure: bool,
    /// A new mode shape to draw.
    pub shape: bool,
}

impl Session {
    /// Loads `scenario` and asks for its solve in `band`; the solver threads
    /// wake `ctx` with each reply.
    pub fn new(ctx: &egui::Context, scenario: Scenario, band: (f64, f64), zeta: f64) -> Session {
        let solves = SolverThread::spawn(SolveBackend::default(), wake(ctx));
        let sweeps = SolverThread::spawn(SweepBackend { yield_to: solves.busy() }, wake(ctx));
        let mut session = Session {
            edit: scenario.clone(),
            loaded: scenario,
            band,
            initial_band: band,
            zeta,
            solves,
            shapes: SolverThread::spawn(ShapeBackend, wake(ctx)),
            sweeps,
            solution: LatestReply::default(),
            asked: Vec::new(),
            latency: None,
            shape_key: None,
            shape: None,
            shape_error: None,
            sweep: None,
            sweep_key: None,
            selected: None,
            refused: None,
            estimate: None,
        };
        session.resolve();
        session
    }

    pub fn apply(&mut self, action: SessionAction) {
        match action {
            SessionAction::Edit(scenario) => self.edit = *scenario,
            SessionAction::Band(band) => self.band = band,
            SessionAction::Mu(mu) => self.edit.friction.mu = mu,
            SessionAction::Resolve => self.resolve(),
            SessionAction::Select(index) => {
                self.selected = Some(index);
                self.request_shape();
            }
            SessionAction::ResetToScenario => {
                self.edit = self.loaded.clone();
                self.band = self.initial_band;
                self.resolve();
            }
            SessionAction::Force => {
                self.edit.allow_large = true;
                self.resolve();
            }
        }
    }

    /// Loads a scenario file in place of the current one and solves it; a
    /// bad file changes nothing.
    pub fn open(&mut self, path: &str) -> Result<(), String> {
        let scenario = Scenario::load(path, &[]).map_err(|e| e.to_string())?;
        self.loaded = scenario.clone();
        self.edit = scenario;
        self.resolve();
        Ok(())
    }

    /// Asks for a solve of the edited scenario. A new model is estimated
    /// first (arithmetic, `ModelSize`): one the estimate refuses is not
    /// solved until the user forces it, since the solve runs in this process.
    fn resolve(&mut self) {
        self.refused = None;
        self.estimate = None;
        let structural = self.current().is_none_or(|s| StructureKey::of(&s.scenario) != StructureKey::of(&self.edit));
        if structural {
            let size = ModelSize::estimate(&self.edit);
            if let (Err(e), false) = (size.check(&self.edit, available_memory()), self.edit.allow_large) {
                self.refused = Some(e.to_string().replace(" or allow it with --force", ""));
                return;
            }
            self.estimate = Some(size.describe());
        }
        let id = self.solves.submit(SolveRequest { scenario: self.edit.clone(), band: self.band });
        self.asked.push((id, Instant::now()));
    }

    /// The current good solution, if any.
    pub fn current(&self) -> Option<&LiveSolution> {
        self.solution.good.as_ref().map(|(_, s)| s)
    }

    /// Whether a solve asked for is still unanswered.
    pub fn unanswered(&self) -> bool {
        !self.asked.is_empty()
    }

    /// Whether a solve is queued or running.
    pub fn solving(&self) -> bool {
        self.unanswered() || self.solves.progress().running.is_some()
    }

    /// Whether a solve or a shape is still to come.
    pub fn busy(&self) -> bool {
        self.solving()
            || self.shapes.progress().running.is_some()
            || self.shape_key.is_some_and(|(_, e)| {
                self.shape.as_ref().is_none_or(|m| m.eigenvalue != e) && self.shape_error.is_none()
            })
    }

    /// The error of the newest solve or shape, if it failed.
    pub fn status_error(&self) -> Option<String> {
        self.solution
            .error
            .as_ref()
            .map(|e| format!("solve failed: {e}"))
            .or_else(|| self.shape_error.as_ref().map(|e| format!("mode shape failed: {e}")))
    }

    /// Takes the replies of the three threads.
    pub fn take_replies(&mut self) -> Changes {
        let mut changes = Changes::default();
        for reply in self.solves.poll() {
            let id = reply.id;
            let previous = self.selected_eigenvalue();
            if self.solution.accept(reply) {
                if let Some(pos) = self.asked.iter().position(|(i, _)| *i == id) {
                    self.latency = Some(self.asked[pos].1.elapsed());
                    self.asked.drain(..=pos);
                }
                if self.solution.good.as_ref().is_some_and(|(good, _)| *good == id) {
                    changes.structure |= self.on_new_solution(previous);
                }
            }
        }
        for reply in self.shapes.poll() {
            if reply.id == self.shapes.latest_id() {
                match reply.outcome {
                    Ok(mode) => {
                        self.shape = Some(mode);
                        self.shape_error = None;
                        changes.shape = true;
                    }
                    Err(e) => self.shape_error = Some(e),
                }
            }
        }
        for reply in self.sweeps.poll() {
            // Only the sweep of the newest solution counts; older ones stop early.
            if reply.id == self.sweeps.latest_id() {
                if let Ok(points) = reply.outcome {
                    self.sweep = Some(points);
                }
            }
        }
        changes
    }

    fn selected_eigenvalue(&self) -> Option<ComplexEigenvalue> {
        let sol = self.current()?;
        self.selected.and_then(|i| sol.solution.eigenvalues.get(i).copied())
    }

    /// Keeps the selection on the mode nearest in frequency to the one shown
    /// before (the most unstable mode at first), and starts the μ sweep.
    /// Returns whether the view is to show the solution's structure
    /// undeformed: the first one, or one with new normal modes.
    fn on_new_solution(&mut self, previous: Option<ComplexEigenvalue>) -> bool {
        let Some((_, sol)) = &self.solution.good else { return false };
        let eigenvalues = &sol.solution.eigenvalues;
        let selected = match previous {
            Some(p) => eigenvalues
                .iter()
                .enumerate()
                .min_by(|a, b| {
                    (a.1.frequency_hz - p.frequency_hz).abs().total_cmp(&(b.1.frequency_hz - p.frequency_hz).abs())
                })
                .map(|(i, _)| i),
            None => (!eigenvalues.is_empty()).then_some(0),
        };
        // The sweep varies μ: a new μ alone keeps it, anything else redoes it.
        let key =
            (Arc::as_ptr(&sol.structure) as usize, SolveParameters { mu: 0.0, ..sol.parameters }, sol.solution.band);
        if self.sweep_key != Some(key) {
            self.sweep_key = Some(key);
            self.sweep = None;
            self.sweeps.submit(SweepRequest {
                structure: Arc::clone(&sol.structure),
                parameters: sol.parameters,
                band: sol.solution.band,
                mus: sweep_mus(),
            });
        }
        let new_structure = self.shape.is_none() || sol.rebuilt;
        self.selected = selected;
        self.request_shape();
        new_structure
    }

    fn request_shape(&mut self) {
        let (Some(e), Some((id, sol))) = (self.selected_eigenvalue(), self.solution.good.as_ref()) else { return };
        if self.shape_key == Some((*id, e)) {
            return;
        }
        self.shape_key = Some((*id, e));
        self.shape_error = None;
        let Some(modal) = self.selected.and_then(|i| sol.solution.modal.get(i)) else { return };
        self.shapes.submit(ShapeRequest {
            structure: Arc::clone(&sol.structure),
            parameters: sol.parameters,
            eigenvalue: e,
            modal: modal.clone(),
        });
    }
}
