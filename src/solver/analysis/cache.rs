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
    /// An analysis kept for the cache's whole life, outside the capacity:
    /// the base that a series of studies keeps coming back to.
    pinned: Option<(StructureKey, Arc<Analysis>)>,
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
            pinned: None,
            runs: 0,
            components: ComponentCache::default(),
            spent: Timings::default(),
        }
    }

    /// Whether an analysis for `scenario`'s structure is kept.
    pub fn holds(&self, scenario: &Scenario) -> bool {
        self.find(&StructureKey::of(scenario)).is_some()
    }

    /// The kept or pinned analysis of structure `key`.
    fn find(&self, key: &StructureKey) -> Option<&Arc<Analysis>> {
        self.pinned.iter().chain(&self.kept).find(|(k, _)| k == key).map(|(_, a)| a)
    }

    /// [`get`](Self::get), and the analysis stays kept whatever comes after
    /// (in place of an earlier pinned one), beside the `capacity` others: the
    /// paper's curved scenario, to which its track studies return between
    /// their variants. It costs the memory of one more analysis.
    pub fn pin(&mut self, scenario: &Scenario) -> Result<Arc<Analysis>, AnalysisError> {
        let analysis = self.get(scenario)?;
        let key = StructureKey::of(scenario);
        self.kept.retain(|(k, _)| *k != key);
        self.pinned = Some((key, Arc::clone(&analysis)));
        Ok(analysis)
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
        if let Some(a) = self.find(&key) {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The damped curved scenario on a small model, its rails `length` m long.
    fn small(length: f64) -> Scenario {
        let overrides: Vec<String> = [
            format!("track.rail_length={length}"),
            "mesh.rail_element_length=0.15".into(),
            "mesh.wheel_circumferential_divisions=8".into(),
            "mesh.wheel_element_size=0.08".into(),
            "analysis.cutoff_hz=1000".into(),
        ]
        .to_vec();
        let text = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300-damped.toml"));
        Scenario::from_toml_str(text, "curved-r300-damped", &overrides).unwrap()
    }

    /// A pinned analysis is served after other structures have come and
    /// gone through a capacity of one, the very same one (no new run); the
    /// unpinned ones are dropped as before, and their wheelset reductions
    /// (the same wheelset on every rail length) are served from the
    /// component cache.
    #[test]
    fn a_pinned_analysis_outlives_the_capacity() {
        let mut cache = AnalysisCache::new(1);
        let base = cache.pin(&small(6.0)).unwrap();
        for length in [5.0, 7.0] {
            cache.get(&small(length)).unwrap();
        }
        assert_eq!(cache.runs(), 3);
        assert!(cache.holds(&small(6.0)) && cache.holds(&small(7.0)) && !cache.holds(&small(5.0)));
        assert!(Arc::ptr_eq(&base, &cache.get(&small(6.0)).unwrap()));
        assert_eq!(cache.runs(), 3);
        cache.get(&small(5.0)).unwrap();
        assert_eq!((cache.runs(), cache.reused_reductions()), (4, 3));
    }
}
