//! Scenario in, solution out: the analyses (model, normal modes, modal
//! friction) kept by the structural part of their scenario
//! ([`StructureKey`]), so that every scenario that differs from a kept one
//! only in solve keys (friction and dampers) is solved by a complex step
//! alone; a new analysis whose wheelset (or solid rail) is a kept one's reuses
//! its reduction's interior basis ([`ComponentCache`]). The command line, the
//! studies and the viewer all solve through it.

use std::collections::VecDeque;
use std::sync::Arc;

use crate::solver::analysis::band::Band;
use crate::solver::analysis::stability::SolveParameters;
use crate::solver::analysis::timings::Timings;
use crate::solver::analysis::{Analysis, AnalysisError, ComplexSolution, Shapes};
use crate::solver::numerics::eigen::ComponentCache;
use crate::solver::scenario::keys::StructureKey;
use crate::solver::scenario::Scenario;

/// The most recent analyses, by structure.
pub struct AnalysisCache {
    kept: VecDeque<(StructureKey, Arc<Analysis>)>,
    capacity: usize,
    runs: usize,
    /// The reductions' interior bases, which outlive the analyses: a track
    /// change drops the analysis but not its wheelset.
    components: ComponentCache,
    /// The stages of every analysis run, for a report of where the time went.
    spent: Timings,
}

/// One solve of a scenario through the cache.
pub struct Solved {
    pub analysis: Arc<Analysis>,
    pub solution: ComplexSolution,
    /// Whether the normal modes were computed for this solve.
    pub rebuilt: bool,
}

impl AnalysisCache {
    /// Keeps at most `capacity` (at least 1) analyses; a full model's takes
    /// hundreds of MB.
    pub fn new(capacity: usize) -> Self {
        AnalysisCache {
            kept: VecDeque::new(),
            capacity: capacity.max(1),
            runs: 0,
            components: ComponentCache::default(),
            spent: Timings::default(),
        }
    }

    /// Whether an analysis for `scenario`'s structure is kept.
    pub fn holds(&self, scenario: &Scenario) -> bool {
        let key = StructureKey::of(scenario);
        self.kept.iter().any(|(k, _)| *k == key)
    }

    /// The analysis of `scenario`'s structure: a kept one, else a new one.
    pub fn get(&mut self, scenario: &Scenario) -> Result<Arc<Analysis>, AnalysisError> {
        self.get_timed(scenario, &mut Timings::default()).map(|(a, _)| a)
    }

    /// [`get`](Self::get), with the stages of a new analysis timed; says
    /// whether it is new. Beyond the capacity the oldest kept analysis is
    /// dropped before the new one is built, so that two full models are not
    /// held at once.
    pub fn get_timed(
        &mut self,
        scenario: &Scenario,
        timings: &mut Timings,
    ) -> Result<(Arc<Analysis>, bool), AnalysisError> {
        let key = StructureKey::of(scenario);
        if let Some((_, a)) = self.kept.iter().find(|(k, _)| *k == key) {
            return Ok((Arc::clone(a), false));
        }
        if self.kept.len() == self.capacity {
            self.kept.pop_front();
        }
        let before = timings.stages().len();
        let analysis = Arc::new(Analysis::run_timed(scenario, Some(&self.components), timings)?);
        self.spent.extend(&timings.stages()[before..]);
        self.runs += 1;
        self.kept.push_back((key, Arc::clone(&analysis)));
        Ok((analysis, true))
    }

    /// The complex modes of `scenario` in `band` at its own friction and
    /// damping, with the mode shapes `shapes` asks for.
    pub fn solve(
        &mut self,
        scenario: &Scenario,
        band: Band,
        shapes: Shapes,
        timings: &mut Timings,
    ) -> Result<Solved, AnalysisError> {
        let band = band.within_cutoff(scenario.analysis.cutoff_hz)?;
        let (analysis, rebuilt) = self.get_timed(scenario, timings)?;
        let solution = analysis.solve_timed(&SolveParameters::from_scenario(scenario), band, shapes, timings)?;
        Ok(Solved { analysis, solution, rebuilt })
    }

    /// Normal-mode analyses run so far.
    pub fn runs(&self) -> usize {
        self.runs
    }

    /// How many of them reused a kept reduction's interior basis.
    pub fn reused_reductions(&self) -> usize {
        self.components.hits()
    }

    /// The wall time of each stage summed over the analyses run so far.
    pub fn analysis_stages(&self) -> Vec<(String, std::time::Duration)> {
        self.spent.by_stage()
    }
}
