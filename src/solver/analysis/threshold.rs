//! The stability threshold: the value of a parameter (the friction
//! coefficient in the paper's Fig. 10, or any other) at which the first mode
//! in the band becomes unstable, found by bisection between a stable and an
//! unstable end. What one evaluation costs (a complex solve on shared normal
//! modes, or a new model) is the caller's business: see `study::threshold`.

use serde::Serialize;

use crate::solver::analysis::stability::ComplexEigenvalue;

/// A bracketed threshold: stable at `stable`, unstable at `unstable`, the
/// crossing between them (either may be the larger).
#[derive(Clone, Debug, Serialize)]
pub struct Threshold {
    pub stable: f64,
    pub unstable: f64,
    /// The most unstable mode in the band at `unstable`.
    pub mode: ComplexEigenvalue,
    /// Evaluations the bisection took, both ends included.
    pub solves: usize,
}

impl Threshold {
    /// The bracket as (lower, upper).
    pub fn bracket(&self) -> (f64, f64) {
        (self.stable.min(self.unstable), self.stable.max(self.unstable))
    }

    /// The bracket in interval notation with `decimals` decimals, closed
    /// at the unstable end: `(0.0695, 0.0703]` or `[1000, 2000)`.
    pub fn interval(&self, decimals: usize) -> String {
        let (lo, hi) = self.bracket();
        if self.unstable > self.stable {
            format!("({lo:.decimals$}, {hi:.decimals$}]")
        } else {
            format!("[{lo:.decimals$}, {hi:.decimals$})")
        }
    }

    /// Decimals that tell the two ends apart at the bracket's width.
    pub fn decimals(&self) -> usize {
        let width = (self.unstable - self.stable).abs();
        if width > 0.0 {
            (-width.log10().floor()).max(0.0) as usize
        } else {
            6
        }
    }
}

/// Why no threshold was bracketed.
#[derive(Debug, thiserror::Error)]
pub enum ThresholdError<E> {
    /// Both ends on the same side: bisection needs one stable and one
    /// unstable end. The most negative ζ at each end (`None`: no mode in
    /// the band) says how far each is from the threshold.
    #[error("{} at both ends of the interval: most negative zeta {} at {low}, {} at {high} (unstable below {zeta})",
        if *.unstable { "unstable" } else { "stable" }, show(.low_zeta), show(.high_zeta))]
    NoCrossing { unstable: bool, low: f64, high: f64, low_zeta: Option<f64>, high_zeta: Option<f64>, zeta: f64 },
    /// An evaluation failed.
    #[error("{0}")]
    Evaluation(E),
}

fn show(zeta: &Option<f64>) -> String {
    zeta.map_or_else(|| "none (no mode in the band)".into(), |z| format!("{z:.5}"))
}

/// Bisects x in `interval` (low, high) until the bracket is at most
/// `tolerance` wide. `most_unstable(x)` gives the most unstable mode in the
/// band at x (`None` when the band is empty, which counts as stable); x is
/// unstable when that mode's ζ is below `zeta`. Both ends are evaluated
/// first and either may be the stable one. Assumes a single crossing in the
/// interval (bisection finds one crossing, not all).
pub fn bisect<E>(
    interval: (f64, f64),
    zeta: f64,
    tolerance: f64,
    mut most_unstable: impl FnMut(f64) -> Result<Option<ComplexEigenvalue>, E>,
) -> Result<Threshold, ThresholdError<E>> {
    let mut solves = 0;
    let mut at = |x: f64| {
        solves += 1;
        most_unstable(x).map_err(ThresholdError::Evaluation)
    };
    let (low, high) = interval;
    let (at_low, at_high) = (at(low)?, at(high)?);
    let unstable = |m: Option<ComplexEigenvalue>| m.filter(|m| m.damping_ratio < zeta);
    let (mut stable, mut bad, mut mode) = match (unstable(at_low), unstable(at_high)) {
        (Some(m), None) => (high, low, m),
        (None, Some(m)) => (low, high, m),
        (both, _) => {
            let z = |m: Option<ComplexEigenvalue>| m.map(|m| m.damping_ratio);
            return Err(ThresholdError::NoCrossing {
                unstable: both.is_some(),
                low,
                high,
                low_zeta: z(at_low),
                high_zeta: z(at_high),
                zeta,
            });
        }
    };
    while (bad - stable).abs() > tolerance {
        let mid = 0.5 * (stable + bad);
        // Adjacent floating-point numbers: the bracket cannot shrink further.
        if mid == stable || mid == bad {
            break;
        }
        match at(mid)? {
            Some(m) if m.damping_ratio < zeta => {
                bad = mid;
                mode = m;
            }
            _ => stable = mid,
        }
    }
    Ok(Threshold { stable, unstable: bad, mode, solves })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mode whose ζ falls linearly through zero at x = 0.3 (ζ = 0.3 − x):
    /// the bracket holds the exact crossing of ζ = −0.001, 0.301, whichever
    /// end is the unstable one.
    #[test]
    fn brackets_a_linear_crossing_from_either_side() {
        let mode = |zeta: f64| ComplexEigenvalue {
            real: 0.0,
            imag: 1.0,
            frequency_hz: 100.0,
            damping_ratio: zeta,
            wavelength: 0.2,
        };
        let rising = bisect::<&str>((0.0, 0.8), -0.001, 1e-4, |x| Ok(Some(mode(0.3 - x)))).unwrap();
        let (lo, hi) = rising.bracket();
        assert!(lo < 0.301 && 0.301 <= hi && hi - lo <= 1e-4, "{rising:?}");
        assert_eq!((rising.stable, rising.unstable), (lo, hi));
        assert!(
            rising.interval(4).starts_with("(0.30") && rising.mode.damping_ratio < -0.001,
            "{}",
            rising.interval(4)
        );
        assert_eq!(rising.decimals(), 5);
        let falling = bisect::<&str>((-0.8, 0.0), -0.001, 1e-4, |x| Ok(Some(mode(0.3 + x)))).unwrap();
        assert!(falling.unstable < -0.301 + 1e-12 && -0.301 < falling.stable, "{falling:?}");
        assert!(falling.interval(2).starts_with("[-0.30") && falling.interval(2).ends_with(')'));
        assert_eq!(falling.solves, 2 + 13);
    }

    #[test]
    fn same_side_at_both_ends_names_both_zetas() {
        let mode = |zeta: f64| ComplexEigenvalue {
            real: 0.0,
            imag: 1.0,
            frequency_hz: 100.0,
            damping_ratio: zeta,
            wavelength: 0.2,
        };
        let e = bisect::<&str>((0.0, 1.0), -0.001, 1e-3, |x| Ok(Some(mode(-0.01 - x)))).unwrap_err().to_string();
        assert_eq!(e, "unstable at both ends of the interval: most negative zeta -0.01000 at 0, -1.01000 at 1 (unstable below -0.001)");
        let e =
            bisect::<&str>((0.0, 1.0), -0.001, 1e-3, |x| Ok((x > 0.5).then(|| mode(0.01)))).unwrap_err().to_string();
        assert!(e.starts_with("stable at both ends") && e.contains("none (no mode in the band) at 0"), "{e}");
        let e = bisect((0.0, 1.0), -0.001, 1e-3, |_| Err::<Option<ComplexEigenvalue>, _>("no model")).unwrap_err();
        assert_eq!(e.to_string(), "no model");
    }
}
