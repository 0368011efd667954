//! The frequency band of the reported complex modes (the paper's 20–1200 Hz),
//! validated once where it enters.

use serde::{Serialize, Serializer};

/// A frequency band [low, high] in Hz with 0 ≤ low < high, both finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    low: f64,
    high: f64,
}

/// Why a band was refused; one line each, phrased to follow the word
/// "band" or the argument it came from (`--band`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BandError {
    #[error("expects MIN:MAX in Hz with 0 <= MIN < MAX, got `{0}`")]
    Syntax(String),
    #[error("needs 0 <= MIN < MAX (finite, Hz), got {0}:{1}")]
    Range(f64, f64),
    #[error("top {high} Hz is above the normal-mode cutoff analysis.cutoff_hz = {cutoff} Hz")]
    AboveCutoff { high: f64, cutoff: f64 },
}

impl Band {
    /// The paper's band of corrugation frequencies.
    pub const PAPER: Band = Band { low: 20.0, high: 1200.0 };

    pub fn new(low: f64, high: f64) -> Result<Band, BandError> {
        if low.is_finite() && high.is_finite() && low >= 0.0 && low < high {
            Ok(Band { low, high })
        } else {
            Err(BandError::Range(low, high))
        }
    }

    /// `MIN:MAX` in Hz.
    pub fn parse(text: &str) -> Result<Band, BandError> {
        let bad = || BandError::Syntax(text.to_string());
        let (lo, hi) = text.split_once(':').ok_or_else(bad)?;
        let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
        let hi: f64 = hi.trim().parse().map_err(|_| bad())?;
        Band::new(lo, hi).map_err(|_| bad())
    }

    /// The band, if the normal modes (extracted up to `cutoff_hz`) reach its top.
    pub fn within_cutoff(self, cutoff_hz: f64) -> Result<Band, BandError> {
        if self.high > cutoff_hz {
            Err(BandError::AboveCutoff { high: self.high, cutoff: cutoff_hz })
        } else {
            Ok(self)
        }
    }

    pub fn low(&self) -> f64 {
        self.low
    }

    pub fn high(&self) -> f64 {
        self.high
    }

    /// Whether `frequency_hz` lies in [low, high].
    pub fn contains(&self, frequency_hz: f64) -> bool {
        self.low <= frequency_hz && frequency_hz <= self.high
    }
}

impl std::fmt::Display for Band {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}–{} Hz", self.low, self.high)
    }
}

/// As `[low, high]`, the form the JSON outputs have always had.
impl Serialize for Band {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (self.low, self.high).serialize(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_are_checked_where_they_are_made() {
        assert_eq!(Band::parse("20:1200").unwrap(), Band::PAPER);
        assert_eq!(Band::parse(" 0 : 5 ").unwrap(), Band::new(0.0, 5.0).unwrap());
        for bad in ["", "20", "20:", "a:b", "5:5", "10:5", "-1:5", "0:inf", "nan:5"] {
            let e = Band::parse(bad).unwrap_err();
            assert!(matches!(e, BandError::Syntax(_)), "{bad}: {e}");
        }
        assert!(Band::new(0.0, f64::NAN).is_err());
        let e = Band::PAPER.within_cutoff(1000.0).unwrap_err().to_string();
        assert!(e.contains("1200") && e.contains("analysis.cutoff_hz = 1000"), "{e}");
        assert!(Band::PAPER.contains(20.0) && Band::PAPER.contains(1200.0) && !Band::PAPER.contains(1200.1));
    }
}
