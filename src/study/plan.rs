//! The grid of a sweep: every combination of the varied values (the last
//! `--vary` varies fastest), each checked as a scenario before any solve,
//! grouped by the values of its structural keys (one normal-mode analysis
//! per group) and optionally cut into shards.

use std::collections::HashMap;

use super::vary::{Role, Variable};
use crate::solver::analysis::stability::SolveParameters;
use crate::solver::scenario::{Scenario, ScenarioError};

/// Most combinations one sweep may hold.
pub const MAX_COMBINATIONS: usize = 1_000_000;

/// Why a sweep's grid was refused. The messages read after the argument
/// they are about (`--vary`, or `--shard` for [`PlanError::BadShard`]),
/// which the command line puts in front.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    #[error("names an unknown key `{key}`; valid keys: {valid}")]
    UnknownKey { key: String, valid: String },
    #[error("{key}={value}: {cause}")]
    BadValue { key: String, value: f64, cause: String },
    #[error(transparent)]
    Scenario(ScenarioError),
    #[error("has no key to vary")]
    Empty,
    #[error("gives more than {MAX_COMBINATIONS} combinations")]
    TooMany,
    #[error("expects K/N with 1 <= K <= N, got `{0}`")]
    BadShard(String),
}

/// `--shard K/N`: this run's share of a study split over N runs (K from 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub fn parse(text: &str) -> Result<Shard, PlanError> {
        let bad = || PlanError::BadShard(text.to_string());
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) =
            (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether unit `i` (a group or a combination) belongs to this shard.
    fn holds(&self, i: usize) -> bool {
        i % self.count == self.index - 1
    }
}

/// One parameter set of the sweep.
#[derive(Clone, Debug)]
pub struct Combination {
    /// Position in the whole grid (all shards), 0-based.
    pub index: usize,
    /// The value of each variable, in `Plan::variables` order.
    pub values: Vec<f64>,
    /// What the complex step solves with, from the fully overridden scenario.
    pub parameters: SolveParameters,
}

/// Combinations that share their structural values, hence one model and one
/// set of normal modes.
#[derive(Clone, Debug)]
pub struct Group {
    /// The scenario with the base overrides and the group's structural
    /// values (its friction and dampers are those of the file: each
    /// combination brings its own `SolveParameters`).
    pub scenario: Scenario,
    /// Positions in `Plan::combinations`, in grid order.
    pub members: Vec<usize>,
}

/// The combinations this run solves, grouped for reuse.
#[derive(Clone, Debug)]
pub struct Plan {
    pub variables: Vec<Variable>,
    /// Size of the whole grid, all shards together.
    pub total: usize,
    /// This run's combinations in grid order.
    pub combinations: Vec<Combination>,
    pub groups: Vec<Group>,
}

impl Plan {
    /// The plan for a scenario text (`origin` names it in errors), the
    /// `--set` overrides, the variables and an optional shard.
    ///
    /// A shard takes every N-th group when the grid has at least N groups,
    /// so that each shard computes only its own normal modes; with fewer
    /// groups it takes every N-th combination. Either way the shards are
    /// disjoint and together hold the whole grid.
    pub fn new(
        text: &str,
        origin: &str,
        overrides: &[String],
        variables: Vec<Variable>,
        shard: Option<Shard>,
    ) -> Result<Plan, PlanError> {
        if variables.is_empty() {
            return Err(PlanError::Empty);
        }
        let total = variables
            .iter()
            .try_fold(1usize, |n, v| n.checked_mul(v.values.len()).filter(|&n| n <= MAX_COMBINATIONS))
            .ok_or(PlanError::TooMany)?;
        let load = |extra: &[(usize, f64)]| -> Result<Scenario, PlanError> {
            let values: Vec<(&str, f64)> = extra.iter().map(|&(v, x)| (variables[v].key.as_str(), x)).collect();
            scenario_with(text, origin, overrides, &values)
        };
        // Each key and each of its values alone first, so that a bad value
        // is reported with the key it came from.
        for (v, variable) in variables.iter().enumerate() {
            for &x in &variable.values {
                load(&[(v, x)]).map_err(|e| match e {
                    PlanError::Scenario(cause) => {
                        PlanError::BadValue { key: variable.key.clone(), value: x, cause: cause.to_string() }
                    }
                    other => other,
                })?;
            }
        }
        let structural: Vec<usize> =
            (0..variables.len()).filter(|&v| variables[v].role() == Role::Structural).collect();
        let values_of = |index: usize| -> Vec<f64> {
            let mut rest = index;
            let mut values = vec![0.0; variables.len()];
            for (v, variable) in variables.iter().enumerate().rev() {
                values[v] = variable.values[rest % variable.values.len()];
                rest /= variable.values.len();
            }
            values
        };
        // Group keys in order of first appearance in the grid.
        let mut group_keys: HashMap<Vec<u64>, usize> = HashMap::new();
        let mut group_of = Vec::with_capacity(total);
        for index in 0..total {
            let values = values_of(index);
            let key: Vec<u64> = structural.iter().map(|&v| values[v].to_bits()).collect();
            let next = group_keys.len();
            group_of.push(*group_keys.entry(key).or_insert(next));
        }
        let by_group = shard.is_some_and(|s| group_keys.len() >= s.count);
        let selected = |index: usize| match shard {
            None => true,
            Some(s) if by_group => s.holds(group_of[index]),
            Some(s) => s.holds(index),
        };
        let mut combinations = Vec::new();
        let mut groups: Vec<Group> = Vec::new();
        let mut position_of: HashMap<usize, usize> = HashMap::new();
        for index in (0..total).filter(|&i| selected(i)) {
            let values = values_of(index);
            let all: Vec<(usize, f64)> = values.iter().copied().enumerate().collect();
            let parameters = SolveParameters::from_scenario(&load(&all)?);
            let g = group_of[index];
            let position = match position_of.get(&g) {
                Some(&p) => p,
                None => {
                    let own: Vec<(usize, f64)> = structural.iter().map(|&v| (v, values[v])).collect();
                    groups.push(Group { scenario: load(&own)?, members: Vec::new() });
                    position_of.insert(g, groups.len() - 1);
                    groups.len() - 1
                }
            };
            groups[position].members.push(combinations.len());
            combinations.push(Combination { index, values, parameters });
        }
        Ok(Plan { variables, total, combinations, groups })
    }
}

/// The scenario of `text` (`origin` names it in errors) with the `--set`
/// overrides, then each (key, value) pair set.
pub fn scenario_with(
    text: &str,
    origin: &str,
    overrides: &[String],
    values: &[(&str, f64)],
) -> Result<Scenario, PlanError> {
    let mut all = overrides.to_vec();
    all.extend(values.iter().map(|&(key, x)| override_text(key, x)));
    Scenario::from_toml_str(text, origin, &all).map_err(|e| match e {
        ScenarioError::UnknownKey { key, valid } => PlanError::UnknownKey { key, valid },
        other => PlanError::Scenario(other),
    })
}

/// `key=value` as `--set` reads it. Rust prints an f64 in its shortest
/// round-trip form, and a whole number without a decimal point (TOML then
/// reads an integer, which the integer fields need and float fields accept).
fn override_text(key: &str, value: f64) -> String {
    format!("{key}={value}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::vary::parse_all;

    const CURVED: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300.toml"));

    fn plan(vary: &[&str], shard: Option<Shard>) -> Result<Plan, PlanError> {
        let vars = parse_all(&vary.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap();
        Plan::new(CURVED, "curved", &[], vars, shard)
    }

    #[test]
    fn last_key_varies_fastest_and_solve_keys_share_a_group() {
        let p = plan(&["sleeper.k_v=30e6,40e6", "mu=0.2,0.3,0.4", "sleeper.c_l=0,1000"], None).unwrap();
        assert_eq!(p.total, 12);
        assert_eq!(p.combinations[1].values, [30e6, 0.2, 1000.0]);
        assert_eq!(p.combinations[2].values, [30e6, 0.3, 0.0]);
        assert_eq!(p.combinations[6].values, [40e6, 0.2, 0.0]);
        assert_eq!(p.groups.len(), 2);
        assert_eq!(p.groups[1].members, (6..12).collect::<Vec<_>>());
        assert_eq!(p.groups[1].scenario.sleeper.k_v, 40e6);
        let c = &p.combinations[3];
        assert_eq!(
            (c.parameters.mu, c.parameters.damping[crate::solver::model::assembly::DamperGroup::SleeperLateral]),
            (0.3, 1000.0)
        );
    }

    #[test]
    fn velocity_law_keys_reach_the_solve_parameters() {
        let p = plan(&["friction.velocity.enabled=1", "friction.velocity.decay=0,6.808"], None);
        // `enabled` is a boolean: a number is refused with the field named.
        let e = p.unwrap_err().to_string();
        assert!(e.contains("friction.velocity.enabled") && !e.contains('\n'), "{e}");
        let vars = parse_all(&["friction.velocity.decay=0,6.808".into()]).unwrap();
        let p = Plan::new(CURVED, "c", &["friction.velocity.enabled=true".into()], vars, None).unwrap();
        assert_eq!(p.groups.len(), 1);
        assert_eq!(p.combinations[0].parameters.slope, 0.0);
        assert!(p.combinations[1].parameters.slope < 0.0);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = plan(&["sleeper.kv=1,2"], None).unwrap_err().to_string();
        assert!(
            e.starts_with("names an unknown key `sleeper.kv`") && e.contains("sleeper.k_v") && !e.contains('\n'),
            "{e}"
        );
        let e = plan(&["sleeper.k_v=1e6,-1"], None).unwrap_err().to_string();
        assert!(e.starts_with("sleeper.k_v=-1:") && e.contains("must be positive") && !e.contains('\n'), "{e}");
        let e = plan(&["mesh.wheel_circumferential_divisions=8,9.5"], None).unwrap_err().to_string();
        assert!(e.contains("mesh.wheel_circumferential_divisions=9.5"), "{e}");
        for bad in ["0/2", "3/2", "1", "a/b", "1/0"] {
            assert!(Shard::parse(bad).unwrap_err().to_string().contains("expects K/N"), "{bad}");
        }
    }

    /// Shards are disjoint and hold the whole grid, split by group when
    /// there are enough groups, else by combination.
    #[test]
    fn shards_partition_the_grid() {
        for vary in [&["sleeper.k_v=30e6,40e6,50e6", "mu=0.2,0.3"][..], &["mu=0.1:0.5:0.1"][..]] {
            let whole = plan(vary, None).unwrap();
            let mut seen = Vec::new();
            for k in 1..=3 {
                let part = plan(vary, Some(Shard { index: k, count: 3 })).unwrap();
                assert_eq!(part.groups.len(), 1, "{vary:?} shard {k}/3");
                seen.extend(part.combinations.iter().map(|c| c.index));
            }
            seen.sort();
            assert_eq!(seen, (0..whole.total).collect::<Vec<_>>());
        }
    }
}
