//! Analyses (model, normal modes, modal friction) shared by every scenario
//! of a study that differs from another only in solve keys: friction and
//! dampers (`vary::Role::Solve`) enter the complex step alone, so such
//! scenarios have the same normal modes.

use std::collections::VecDeque;

use super::vary::{role, Role};
use crate::solver::analysis::{Analysis, AnalysisError};
use crate::solver::scenario::Scenario;
use crate::solver::timings::Timings;

/// The structure of a scenario: every dotted key and value except its name
/// and its solve keys. Scenarios with the same structure share an Analysis.
pub fn structure(scenario: &Scenario) -> String {
    fn flatten(prefix: &str, value: &toml::Value, out: &mut Vec<String>) {
        match value {
            toml::Value::Table(table) => {
                for (k, v) in table {
                    let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    flatten(&key, v, out);
                }
            }
            leaf if prefix != "name" && role(prefix) == Role::Structural => out.push(format!("{prefix}={leaf}")),
            _ => {}
        }
    }
    let mut keys = Vec::new();
    // A Scenario is plain data (numbers, strings, booleans): it serialises.
    if let Ok(value) = toml::Value::try_from(scenario) {
        flatten("", &value, &mut keys);
    }
    keys.sort();
    keys.join("\n")
}

/// The most recent analyses, by structure.
pub struct Analyses {
    kept: VecDeque<(String, Analysis)>,
    capacity: usize,
    runs: usize,
}

impl Analyses {
    /// Keeps at most `capacity` (at least 1) analyses; a full model's takes
    /// hundreds of MB.
    pub fn new(capacity: usize) -> Self {
        Analyses { kept: VecDeque::new(), capacity: capacity.max(1), runs: 0 }
    }

    /// Whether an analysis for `scenario`'s structure is kept.
    pub fn holds(&self, scenario: &Scenario) -> bool {
        let key = structure(scenario);
        self.kept.iter().any(|(k, _)| *k == key)
    }

    /// The analysis of `scenario`'s structure: a kept one, else a new one
    /// (the oldest kept is dropped beyond the capacity). A new one is built
    /// from `scenario` itself, so its static step runs at its μ.
    pub fn get(&mut self, scenario: &Scenario) -> Result<&Analysis, AnalysisError> {
        let key = structure(scenario);
        if let Some(i) = self.kept.iter().position(|(k, _)| *k == key) {
            return Ok(&self.kept[i].1);
        }
        let analysis = Analysis::run(scenario, &mut Timings::default())?;
        self.runs += 1;
        if self.kept.len() == self.capacity {
            self.kept.pop_front();
        }
        self.kept.push_back((key, analysis));
        Ok(&self.kept.back().expect("just pushed").1)
    }

    /// Normal-mode analyses run so far.
    pub fn runs(&self) -> usize {
        self.runs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CURVED: &str = include_str!("../../assets/curved-r300.toml");
    const DAMPED: &str = include_str!("../../assets/curved-r300-damped.toml");

    /// The damped scenario differs from the undamped one in dampers only, so
    /// they share their normal modes; μ, the velocity law and dampers never
    /// change the structure, a stiffness does.
    #[test]
    fn solve_keys_do_not_change_the_structure() {
        let load = |text: &str, sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            structure(&Scenario::from_toml_str(text, "t", &sets).unwrap())
        };
        let base = load(CURVED, &[]);
        assert!(base.contains("sleeper.k_v=") && !base.contains("c_l") && !base.contains("name"), "{base}");
        assert_eq!(load(DAMPED, &[]), base);
        assert_eq!(load(CURVED, &["friction.mu=0.8", "friction.velocity.enabled=true", "suspension.c_lateral=5"]), base);
        assert_ne!(load(CURVED, &["sleeper.k_v=40e6"]), base);
        assert_ne!(load(CURVED, &["contact.left_deg=15.28"]), base);
    }
}
