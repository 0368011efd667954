//! The threshold of any scenario key that `sweep --vary` takes: bisection
//! (`solver::analysis::threshold::bisect`) where each step sets the key in the
//! scenario and solves. Solve keys (μ, the friction–velocity law, dampers)
//! reuse one Analysis; structural keys (stiffnesses, angles, mesh, …) need a
//! new model and new normal modes per step.

use std::collections::BTreeMap;

use super::plan::{scenario_with, PlanError};
use super::vary::canonical_key;
use crate::solver::analysis::band::Band;
use crate::solver::analysis::cache::AnalysisCache;
use crate::solver::analysis::stability::{EigenMethod, SolveParameters};
use crate::solver::analysis::threshold::{bisect, Threshold, ThresholdError};
use crate::solver::model::assembly::Dampers;
use crate::solver::model::static_problem;
use crate::solver::model::statics::JournalLoads;
use crate::solver::scenario::keys::{role, Role};
use crate::solver::scenario::Scenario;

/// One threshold search: the scenario, the key and what counts as unstable.
#[derive(Clone, Debug)]
pub struct Search<'a> {
    /// Scenario text, its name in errors, and the `--set` overrides.
    pub text: &'a str,
    pub origin: &'a str,
    pub overrides: &'a [String],
    /// The dotted scenario key (`mu` is `friction.mu`).
    pub key: String,
    /// Frequency band of the modes that count.
    pub band: Band,
    /// Unstable when a mode's ζ is below this.
    pub zeta: f64,
    /// Build models whose estimated size is refused (`--force`).
    pub allow_large: bool,
}

/// A bracketed threshold and what it cost.
#[derive(Clone, Debug)]
pub struct Found {
    pub threshold: Threshold,
    /// Normal-mode analyses the search ran (0 when the given cache
    /// already held the scenario's).
    pub normal_mode_solves: usize,
    /// The interval bisected: the one asked for, or for μ its part where the
    /// static state exists (a wheel lifts off outside it).
    pub searched: (f64, f64),
    /// How many steps each method of the complex step solved.
    pub methods: BTreeMap<EigenMethod, usize>,
}

/// Why a threshold search failed; the messages read after the searched key
/// (the command line puts `--param` in front).
#[derive(Debug, thiserror::Error)]
pub enum SearchError {
    #[error("names an unknown key `{key}`; valid keys: {valid}")]
    UnknownKey { key: String, valid: String },
    #[error("{key}={value}: {cause}")]
    Evaluation { key: String, value: f64, cause: String },
    #[error("{key}={value} (an end of --range): {cause}")]
    RangeEnd { key: String, value: f64, cause: String },
    #[error("{key}: {cause}; give another --range")]
    NoCrossing { key: String, cause: String },
    #[error(
        "{key}: the static state exists nowhere in {low}:{high} (a wheel lifts off throughout); give another --range"
    )]
    NoStaticState { key: String, low: f64, high: f64 },
}

impl<'a> Search<'a> {
    /// A search for `key` as typed (`mu` or a dotted scenario key).
    pub fn new(text: &'a str, origin: &'a str, overrides: &'a [String], key: &str, band: Band, zeta: f64) -> Self {
        Search { text, origin, overrides, key: canonical_key(key).to_string(), band, zeta, allow_large: false }
    }

    /// Whether each step needs new normal modes.
    pub fn role(&self) -> Role {
        role(&self.key)
    }

    /// The scenario with the key set to `value`.
    pub fn scenario(&self, value: f64) -> Result<Scenario, SearchError> {
        let mut scenario =
            scenario_with(self.text, self.origin, self.overrides, &[(&self.key, value)]).map_err(|e| match e {
                PlanError::UnknownKey { key, valid } => SearchError::UnknownKey { key, valid },
                other => self.failed(value, other),
            })?;
        scenario.allow_large = self.allow_large;
        Ok(scenario)
    }

    fn failed(&self, value: f64, cause: impl ToString) -> SearchError {
        SearchError::Evaluation { key: self.key.clone(), value, cause: cause.to_string() }
    }

    /// Bisects the key in `interval` (low, high; either end may be the
    /// stable one) to a bracket at most `tolerance` wide. Both ends are
    /// checked as scenarios before any solve. Analyses come from and stay
    /// in `analyses`.
    pub fn find(
        &self,
        interval: (f64, f64),
        tolerance: f64,
        analyses: &mut AnalysisCache,
    ) -> Result<Found, SearchError> {
        for x in [interval.0, interval.1] {
            self.scenario(x).map_err(|e| match e {
                SearchError::Evaluation { key, value, cause } => SearchError::RangeEnd { key, value, cause },
                other => other,
            })?;
        }
        let interval = self.admissible(interval)?;
        let runs = analyses.runs();
        let mut methods = BTreeMap::new();
        // A solve key that leaves the dampers alone (μ, the friction law, a
        // load) is a series at one damper setting: its damped base is built
        // for the first step (a damper key's steps are each a first request).
        let series = self.role() == Role::Solve && {
            let ends = [interval.0, interval.1].map(|x| self.scenario(x).map(|s| Dampers::from_scenario(&s)));
            matches!(ends, [Ok(a), Ok(b)] if a == b)
        };
        let threshold = bisect(interval, self.zeta, tolerance, |x| {
            let scenario = self.scenario(x)?;
            let analysis = analyses.get(&scenario).map_err(|e| self.failed(x, e))?;
            if series {
                analysis
                    .stability
                    .keep_damped_base(Dampers::from_scenario(&scenario))
                    .map_err(|e| self.failed(x, e))?;
            }
            let found = analysis
                .stability
                .band_eigenvalues(&SolveParameters::from_scenario(&scenario), self.band)
                .map_err(|e| self.failed(x, e))?;
            *methods.entry(found.method).or_insert(0) += 1;
            Ok(found.in_band.into_iter().next())
        })
        .map_err(|e| match e {
            ThresholdError::Evaluation(e) => e,
            other => SearchError::NoCrossing { key: self.key.clone(), cause: other.to_string() },
        })?;
        Ok(Found { threshold, normal_mode_solves: analyses.runs() - runs, searched: interval, methods })
    }

    /// For μ, the lowest part of `interval` where the static state exists
    /// (`StaticProblem::admissible`, no mesh needed), pulled in by a
    /// millionth of its width from ends where a normal force is zero; any
    /// other key's interval as it is.
    fn admissible(&self, interval: (f64, f64)) -> Result<(f64, f64), SearchError> {
        if self.key != "friction.mu" {
            return Ok(interval);
        }
        let scenario = self.scenario(interval.0)?;
        let problem = static_problem(&scenario).map_err(|e| self.failed(interval.0, e))?;
        let windows = problem.admissible(&JournalLoads::from_scenario(&scenario), interval.0, interval.1);
        let no_state = || SearchError::NoStaticState { key: self.key.clone(), low: interval.0, high: interval.1 };
        let &(low, high) = windows.first().ok_or_else(no_state)?;
        let margin = 1e-6 * (high - low);
        Ok((if low > interval.0 { low + margin } else { low }, if high < interval.1 { high - margin } else { high }))
    }
}
