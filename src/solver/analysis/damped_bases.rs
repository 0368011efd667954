//! Which damper settings have a damped base (`qep::diagonal`), and when one
//! is built. A base is a dense QR with all vectors plus their repair
//! (2.9 s on the curved damped model, `railmodes bench`), worth it only
//! for a series of μ or slope values at the same dampers; one request at
//! dampers seen for the first time is served by the dense QR alone (values
//! only for eigenvalues, 1.4 s; with vectors, 2.4 s). A second request at
//! the same dampers builds the base, and a caller that knows a series is
//! coming (a sweep, a threshold search) asks for it up front
//! ([`DampedBases::keep`]).

use std::sync::{Arc, Mutex};

use crate::solver::analysis::friction::ComplexError;
use crate::solver::model::assembly::Dampers;
use crate::solver::numerics::qep::DampedPencil;

/// Bases kept: the damper settings solved most recently (a study
/// alternates between few; a damper slider's new settings must not evict
/// the one a μ sweep keeps using).
const BASES: usize = 2;

/// Damper settings remembered as seen once (without a base): a slider's
/// recent positions, a study's one-off settings.
const SEEN: usize = 8;

/// How a request at some dampers is solved.
pub enum DampedRoute {
    /// The secular equation on this base.
    Base(Arc<DampedPencil>),
    /// The first request at these dampers: the dense QR, no base.
    FirstRequest,
    /// The base failed or is ill-conditioned: the dense QR, as a fallback.
    Unusable,
}

/// A build of a base: `None` when it cannot be used.
type Build<'a> = &'a dyn Fn() -> Result<Option<DampedPencil>, ComplexError>;

#[derive(Default)]
struct Kept {
    /// Least recently used first; `None`: the base failed or is ill-conditioned.
    bases: Vec<(Dampers, Option<Arc<DampedPencil>>)>,
    seen: Vec<Dampers>,
}

/// The kept bases and the settings seen once. The lock is held while a
/// base is built, so that two requests at new dampers (the viewer's solve
/// and its background sweep) build it once.
#[derive(Default)]
pub struct DampedBases {
    kept: Mutex<Kept>,
}

impl DampedBases {
    /// The route of a request at `dampers`: the kept base; none at dampers
    /// not seen before (remembered as seen); a base built now by `build` at
    /// dampers seen once before.
    pub fn route(&self, dampers: Dampers, build: Build<'_>) -> Result<DampedRoute, ComplexError> {
        let mut kept = self.lock();
        if let Some(base) = kept.base(dampers) {
            return Ok(route_of(base));
        }
        if let Some(i) = kept.seen.iter().position(|d| *d == dampers) {
            kept.seen.remove(i);
            return Ok(route_of(kept.build(dampers, build)?));
        }
        if kept.seen.len() == SEEN {
            kept.seen.remove(0);
        }
        kept.seen.push(dampers);
        Ok(DampedRoute::FirstRequest)
    }

    /// The base of `dampers`, built now unless one is kept (None: it cannot
    /// be used, and solves there take the dense QR).
    pub fn keep(&self, dampers: Dampers, build: Build<'_>) -> Result<Option<Arc<DampedPencil>>, ComplexError> {
        let mut kept = self.lock();
        match kept.base(dampers) {
            Some(base) => Ok(base),
            None => {
                kept.seen.retain(|d| *d != dampers);
                kept.build(dampers, build)
            }
        }
    }

    /// The kept base of `dampers`, if one is kept and usable.
    pub fn kept(&self, dampers: Dampers) -> Option<Arc<DampedPencil>> {
        self.lock().bases.iter().find(|(d, _)| *d == dampers).and_then(|(_, p)| p.clone())
    }

    /// Whether a base (usable or not) is kept for `dampers`.
    pub fn holds(&self, dampers: Dampers) -> bool {
        self.lock().bases.iter().any(|(d, _)| *d == dampers)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Kept> {
        self.kept.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Kept {
    /// The kept base of `dampers`, moved to the back (most recently used).
    fn base(&mut self, dampers: Dampers) -> Option<Option<Arc<DampedPencil>>> {
        let i = self.bases.iter().position(|(d, _)| *d == dampers)?;
        let hit = self.bases.remove(i);
        let base = hit.1.clone();
        self.bases.push(hit);
        Some(base)
    }

    fn build(&mut self, dampers: Dampers, build: Build<'_>) -> Result<Option<Arc<DampedPencil>>, ComplexError> {
        let base = build()?.map(Arc::new);
        if self.bases.len() == BASES {
            self.bases.remove(0);
        }
        self.bases.push((dampers, base.clone()));
        Ok(base)
    }
}

fn route_of(base: Option<Arc<DampedPencil>>) -> DampedRoute {
    base.map_or(DampedRoute::Unusable, DampedRoute::Base)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::model::assembly::DamperGroup;
    use std::cell::Cell;

    fn dampers(c: f64) -> Dampers {
        let mut d = Dampers::NONE;
        d[DamperGroup::SleeperVertical] = c;
        d
    }

    /// The first request at new dampers builds nothing, the second builds
    /// once and later ones reuse it; `keep` builds at once; the oldest of
    /// more than `BASES` settings is rebuilt when it comes back. (An
    /// unusable base stands in for a real one: the bookkeeping is the same.)
    #[test]
    fn a_base_is_built_on_the_second_request_or_when_kept() {
        let bases = DampedBases::default();
        let builds = Cell::new(0);
        let build = || {
            builds.set(builds.get() + 1);
            Ok(None)
        };
        let route = |c: f64| bases.route(dampers(c), &build).unwrap();
        assert!(matches!(route(1.0), DampedRoute::FirstRequest));
        assert_eq!(builds.get(), 0);
        assert!(!bases.holds(dampers(1.0)));
        assert!(matches!(route(1.0), DampedRoute::Unusable));
        assert!(matches!(route(1.0), DampedRoute::Unusable));
        assert_eq!(builds.get(), 1);
        assert!(bases.holds(dampers(1.0)));
        bases.keep(dampers(2.0), &build).unwrap();
        bases.keep(dampers(2.0), &build).unwrap();
        assert_eq!(builds.get(), 2);
        assert!(matches!(route(2.0), DampedRoute::Unusable));
        bases.keep(dampers(3.0), &build).unwrap();
        assert_eq!(builds.get(), 3);
        // 1.0 was the least recently used of three.
        assert!(!bases.holds(dampers(1.0)) && bases.holds(dampers(2.0)) && bases.holds(dampers(3.0)));
        assert!(matches!(route(1.0), DampedRoute::FirstRequest));
    }
}
