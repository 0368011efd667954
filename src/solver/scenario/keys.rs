//! Which scenario keys change the structure (a new model and new normal
//! modes) and which enter only the complex step: the one place that decides
//! it. Sweeps, the threshold search, the analysis cache and the viewer all ask
//! here.

use super::Scenario;

/// How a key reaches the solver, which decides what a new value costs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Friction (μ, the friction–velocity law), a damper or a journal load:
    /// enters only the complex step's `SolveParameters`, so the normal modes
    /// are reused.
    Solve,
    /// Anything else (stiffness, geometry, mesh, speed, …): a new model and
    /// new normal modes per value.
    Structural,
}

/// The role of a dotted scenario key: the keys that only
/// `SolveParameters::from_scenario` reads (the friction law, the five damper
/// groups of `Dampers::from_scenario` and the journal loads of
/// `JournalLoads::from_scenario`, which only the static step balances) are
/// solve keys; the name changes nothing and counts as one too.
pub fn role(key: &str) -> Role {
    let damper = matches!(
        key,
        "sleeper.c_v" | "sleeper.c_l" | "suspension.c_vertical" | "suspension.c_lateral" | "suspension.c_longitudinal"
    );
    let load = key.starts_with("suspension.force_");
    if damper || load || key == "name" || key.starts_with("friction.") {
        Role::Solve
    } else {
        Role::Structural
    }
}

/// The structural part of a scenario: every dotted key and value of a
/// structural key, sorted. Scenarios with equal keys have the same model and
/// normal modes.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct StructureKey(String);

impl StructureKey {
    pub fn of(scenario: &Scenario) -> StructureKey {
        fn flatten(prefix: &str, value: &toml::Value, out: &mut Vec<String>) {
            match value {
                toml::Value::Table(table) => {
                    for (k, v) in table {
                        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                        flatten(&key, v, out);
                    }
                }
                leaf if role(prefix) == Role::Structural => out.push(format!("{prefix}={leaf}")),
                _ => {}
            }
        }
        let mut keys = Vec::new();
        // A Scenario is plain data (numbers, strings, booleans): it serialises.
        if let Ok(value) = toml::Value::try_from(scenario) {
            flatten("", &value, &mut keys);
        }
        keys.sort();
        StructureKey(keys.join("\n"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::analysis::stability::SolveParameters;

    const CURVED: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300.toml"));
    const DAMPED: &str = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300-damped.toml"));

    fn load(text: &str, sets: &[String]) -> Scenario {
        Scenario::from_toml_str(text, "t", sets).unwrap()
    }

    /// The damped scenario differs from the undamped one in dampers only, so
    /// they share their normal modes; μ, the velocity law and dampers never
    /// change the structure, a stiffness does.
    #[test]
    fn solve_keys_do_not_change_the_structure() {
        let base = StructureKey::of(&load(CURVED, &[]));
        assert!(base.0.contains("sleeper.k_v=") && !base.0.contains("c_l") && !base.0.contains("name"), "{base:?}");
        assert_eq!(StructureKey::of(&load(DAMPED, &[])), base);
        let sets = ["friction.mu=0.8", "friction.velocity.enabled=true", "suspension.c_lateral=5"].map(String::from);
        assert_eq!(StructureKey::of(&load(CURVED, &sets)), base);
        assert_ne!(StructureKey::of(&load(CURVED, &["sleeper.k_v=40e6".into()])), base);
        assert_ne!(StructureKey::of(&load(CURVED, &["contact.left_deg=15.28".into()])), base);
    }

    /// Against the solver itself, key by key: a new value of a solve key
    /// leaves the structure key and changes what the complex step reads
    /// (`SolveParameters`) with the friction–velocity law on or off (μ is read
    /// from one or the other); a new value of a structural key changes the
    /// structure key. Every numeric key of the shipped scenario is tried.
    #[test]
    fn every_key_has_the_role_the_solver_gives_it() {
        let table: toml::Table = DAMPED.parse().unwrap();
        fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
            for (k, v) in t {
                let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                match v {
                    toml::Value::Table(t) => walk(&key, t, out),
                    leaf => out.push((key, leaf.clone())),
                }
            }
        }
        let mut keys = Vec::new();
        walk("", &table, &mut keys);
        let mut tried = 0;
        for (key, value) in keys {
            let changed = match value {
                toml::Value::Float(v) => format!("{key}={}", if v == 0.0 { 0.5 } else { v * 1.1 }),
                toml::Value::Integer(v) => format!("{key}={}", v + 2),
                _ => continue,
            };
            let mut parameters_moved = false;
            for law in ["friction.velocity.enabled=false", "friction.velocity.enabled=true"] {
                let base = load(DAMPED, &[law.into()]);
                let Ok(other) = Scenario::from_toml_str(DAMPED, "t", &[law.into(), changed.clone()]) else {
                    continue;
                };
                tried += 1;
                let same_structure = StructureKey::of(&other) == StructureKey::of(&base);
                parameters_moved |= SolveParameters::from_scenario(&other) != SolveParameters::from_scenario(&base);
                match role(&key) {
                    Role::Solve => assert!(same_structure, "{changed}: a solve key changed the structure"),
                    Role::Structural => assert!(!same_structure, "{changed}: a structural key left the structure"),
                }
            }
            if role(&key) == Role::Solve {
                assert!(parameters_moved, "{changed}: a solve key that the complex step does not read");
            }
        }
        assert!(tried > 60, "only {tried} cases tried");
    }
}
