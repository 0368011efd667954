//! `--vary KEY=SPEC`: one varied scenario key and its values, where SPEC is
//! a range `a:b:step` (a, a + step, … up to b inclusive) or a comma list.

use crate::solver::scenario::keys::role;
pub use crate::solver::scenario::keys::Role;

/// Most values one `--vary` may produce (a typo such as a step of 1e-9
/// should fail at once, not allocate for minutes).
pub const MAX_VALUES: usize = 100_000;

/// Why a varied key and its values were refused; each message is one line
/// naming the key and the fault, phrased to follow the argument it came from
/// (the command line puts `--vary` in front).
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum VaryError {
    #[error("expects KEY=SPEC with SPEC a:b:step or a comma list, got `{0}`")]
    Syntax(String),
    #[error("{key}: `{text}` is not a number")]
    NotANumber { key: String, text: String },
    #[error("{key}: `{spec}` is not a range a:b:step (three numbers separated by `:`)")]
    BadRange { key: String, spec: String },
    #[error("{key}: the step must be positive, got {step}")]
    BadStep { key: String, step: f64 },
    #[error("{key}: the range end {end} is below its start {start}")]
    Reversed { key: String, start: f64, end: f64 },
    #[error("{key}: more than {MAX_VALUES} values")]
    TooMany { key: String },
    #[error("{0} is given twice")]
    Duplicate(String),
}

/// One varied scenario key and its values, in the order given.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// The scenario's dotted key (`mu` is stored as `friction.mu`).
    pub key: String,
    pub values: Vec<f64>,
}

impl Variable {
    /// Parses `KEY=SPEC`. The key is not checked against a scenario here
    /// (see `plan::Plan::new`), only its spelling.
    pub fn parse(text: &str) -> Result<Variable, VaryError> {
        let syntax = || VaryError::Syntax(text.to_string());
        let (key, spec) = text.split_once('=').ok_or_else(syntax)?;
        let (key, spec) = (key.trim(), spec.trim());
        if key.is_empty() || spec.is_empty() || key.contains(char::is_whitespace) {
            return Err(syntax());
        }
        // Errors name the key as typed; the table names it canonically.
        let typed = key.to_string();
        let key = typed.clone();
        let number = |t: &str| -> Result<f64, VaryError> {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| VaryError::NotANumber { key: key.clone(), text: t.trim().to_string() })
        };
        let values = if spec.contains(':') {
            let parts: Vec<&str> = spec.split(':').collect();
            let [a, b, step] = parts[..] else {
                return Err(VaryError::BadRange { key, spec: spec.to_string() });
            };
            let (a, b, step) = (number(a)?, number(b)?, number(step)?);
            range(&key, a, b, step)?
        } else {
            spec.split(',').map(number).collect::<Result<Vec<_>, _>>()?
        };
        if values.len() > MAX_VALUES {
            return Err(VaryError::TooMany { key });
        }
        Ok(Variable { key: canonical_key(&typed).to_string(), values })
    }

    pub fn role(&self) -> Role {
        role(&self.key)
    }
}

/// The dotted scenario key of a key as typed: `mu` is `friction.mu`.
pub fn canonical_key(typed: &str) -> &str {
    if typed == "mu" {
        "friction.mu"
    } else {
        typed
    }
}

/// Parses every `--vary` argument; a key may appear once.
pub fn parse_all(texts: &[String]) -> Result<Vec<Variable>, VaryError> {
    let mut out: Vec<Variable> = Vec::with_capacity(texts.len());
    for text in texts {
        let v = Variable::parse(text)?;
        if out.iter().any(|o| o.key == v.key) {
            return Err(VaryError::Duplicate(v.key));
        }
        out.push(v);
    }
    Ok(out)
}

/// a, a + step, … while ≤ b (with a tolerance of 1e-9 steps, so that
/// `0:0.8:0.01` ends at 0.8), each rounded to 12 significant digits so that
/// 3 × 0.1 is written 0.3 in the table and in the scenario override.
fn range(key: &str, a: f64, b: f64, step: f64) -> Result<Vec<f64>, VaryError> {
    if !(step > 0.0) {
        return Err(VaryError::BadStep { key: key.to_string(), step });
    }
    if b < a {
        return Err(VaryError::Reversed { key: key.to_string(), start: a, end: b });
    }
    let steps = ((b - a) / step + 1e-9).floor();
    if steps >= MAX_VALUES as f64 {
        return Err(VaryError::TooMany { key: key.to_string() });
    }
    let round = |v: f64| format!("{v:.11e}").parse::<f64>().unwrap_or(v);
    Ok((0..=steps as usize).map(|i| round(a + i as f64 * step)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_includes_its_end_and_reads_cleanly() {
        let v = Variable::parse("mu=0:0.8:0.01").unwrap();
        assert_eq!(v.key, "friction.mu");
        assert_eq!(v.values.len(), 81);
        assert_eq!(v.values[30], 0.3);
        assert_eq!(*v.values.last().unwrap(), 0.8);
        assert_eq!(Variable::parse("sleeper.k_v=1e6:2e6:0.3e6").unwrap().values, [1e6, 1.3e6, 1.6e6, 1.9e6]);
        assert_eq!(Variable::parse("x=2:2:1").unwrap().values, [2.0]);
    }

    #[test]
    fn list_keeps_its_order() {
        let v = Variable::parse("sleeper.c_l=0,5454.5, 54545,109090").unwrap();
        assert_eq!(v.values, [0.0, 5454.5, 54545.0, 109090.0]);
        assert_eq!(v.role(), Role::Solve);
        assert_eq!(Variable::parse("sleeper.k_v=1,2").unwrap().role(), Role::Structural);
        assert_eq!(Variable::parse("friction.velocity.decay=1,2").unwrap().role(), Role::Solve);
    }

    /// Every fault gives one line that names the argument and what is wrong.
    #[test]
    fn bad_specs_name_their_fault() {
        let cases = [
            ("mu", "expects KEY=SPEC"),
            ("=0,1", "expects KEY=SPEC"),
            ("mu=", "expects KEY=SPEC"),
            ("mu=0:0.8", "is not a range a:b:step"),
            ("mu=0:0.8:0.1:2", "is not a range a:b:step"),
            ("mu=0:x:0.1", "`x` is not a number"),
            ("mu=0,,1", "`` is not a number"),
            ("mu=0,nan", "`nan` is not a number"),
            ("mu=0:0.8:0", "the step must be positive, got 0"),
            ("mu=0:0.8:-0.1", "the step must be positive"),
            ("mu=0.8:0:0.1", "range end 0 is below its start 0.8"),
            ("mu=0:1:1e-9", "more than 100000 values"),
        ];
        for (text, needle) in cases {
            let e = Variable::parse(text).unwrap_err().to_string();
            assert!(e.contains(needle) && !e.contains('\n'), "{text}: {e}");
            if text.starts_with("mu=") && !needle.contains("KEY=SPEC") {
                assert!(e.starts_with("mu: "), "{text}: {e}");
            }
        }
        let e = parse_all(&["mu=0,1".into(), "friction.mu=0.2".into()]).unwrap_err();
        assert_eq!(e, VaryError::Duplicate("friction.mu".into()));
    }
}
