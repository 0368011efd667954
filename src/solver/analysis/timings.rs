//! Wall time of each stage of an analysis, for `--timings`, and an optional
//! observer told of each stage as it starts, for a progress display.

use std::sync::Arc;
use std::time::{Duration, Instant};

/// Told the name of each stage as it starts, and of progress within a long
/// one ("normal modes: 3 of 7 spectrum slices"); called from solver threads.
pub type StageObserver = Arc<dyn Fn(&str) + Send + Sync>;

#[derive(Clone, Default)]
pub struct Timings {
    stages: Vec<(String, Duration)>,
    observer: Option<StageObserver>,
}

impl std::fmt::Debug for Timings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Timings").field("stages", &self.stages).finish_non_exhaustive()
    }
}

impl Timings {
    /// Timings that also tell `observer` where the analysis is.
    pub fn observed(observer: StageObserver) -> Timings {
        Timings { stages: Vec::new(), observer: Some(observer) }
    }

    /// Runs `f`, recording its wall time under `stage`.
    pub fn time<T>(&mut self, stage: &str, f: impl FnOnce() -> T) -> T {
        self.tell(stage);
        let start = Instant::now();
        let out = f();
        self.stages.push((stage.to_string(), start.elapsed()));
        out
    }

    /// Passes a progress message to the observer, if any.
    pub fn tell(&self, message: &str) {
        if let Some(observer) = &self.observer {
            observer(message);
        }
    }

    /// The observer, for code that reports progress from inside a stage.
    pub fn observer(&self) -> Option<StageObserver> {
        self.observer.clone()
    }

    pub fn stages(&self) -> &[(String, Duration)] {
        &self.stages
    }

    pub fn total(&self) -> Duration {
        self.stages.iter().map(|(_, d)| *d).sum()
    }

    /// Appends stages timed elsewhere (another analysis's).
    pub fn extend(&mut self, stages: &[(String, Duration)]) {
        self.stages.extend_from_slice(stages);
    }

    /// The time of each stage name summed over its repeats, in the order the
    /// names first came.
    pub fn by_stage(&self) -> Vec<(String, Duration)> {
        let mut sums: Vec<(String, Duration)> = Vec::new();
        for (name, d) in &self.stages {
            match sums.iter_mut().find(|(n, _)| n == name) {
                Some((_, sum)) => *sum += *d,
                None => sums.push((name.clone(), *d)),
            }
        }
        sums
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Repeats of a stage name add up under its first place; others keep
    /// their order.
    #[test]
    fn stages_sum_by_name_in_first_seen_order() {
        let mut t = Timings::default();
        let ms = Duration::from_millis;
        t.extend(&[("assembly".into(), ms(3)), ("normal modes".into(), ms(5)), ("assembly".into(), ms(4))]);
        assert_eq!(t.by_stage(), vec![("assembly".to_string(), ms(7)), ("normal modes".to_string(), ms(5))]);
        assert_eq!(t.total(), ms(12));
    }
}
