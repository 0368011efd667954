//! Running a plan: per group one `Analysis` (model and normal modes), then
//! the group's complex solves in parallel (rayon); each finished parameter
//! set goes to the row stream at once, and at the end the modes are tracked
//! along the last varied key: by MAC between neighbouring steps solved on
//! the same normal modes, by frequency across steps with different ones
//! (their modal vectors are in different bases).

use crate::solver::analysis::band::Band;
use crate::solver::model::assembly::Dampers;
use crate::solver::model::EnergyShares;
use std::collections::{BTreeMap, HashMap};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use faer::{c64, Col};
use rayon::prelude::*;

use super::plan::{Combination, Plan};
use super::table::{Row, RowStream, Table};
use super::track::{frequency_similarity, track_line, LINK_THRESHOLD};
use crate::solver::analysis::friction::ComplexError;
use crate::solver::analysis::stability::{mac, ComplexEigenvalue, EigenMethod};
use crate::solver::analysis::timings::Timings;
use crate::solver::analysis::{Analysis, AnalysisError, Shapes};
use crate::solver::numerics::eigen::ComponentCache;

/// What every solve of the sweep shares.
#[derive(Clone, Copy, Debug)]
pub struct SweepOptions {
    /// Frequency band of the reported modes.
    pub band: Band,
    /// A mode is unstable when its ζ is below this.
    pub zeta: f64,
}

/// Told of the sweep's progress (the command line draws a bar from it).
/// Called from the solving threads.
pub trait Progress: Sync {
    /// Group `group` (of `groups`) starts its normal-mode analysis.
    fn analysis(&self, _group: usize, _groups: usize) {}
    /// One more parameter set is finished (solved or failed).
    fn finished(&self) {}
    /// A parameter set failed; `message` names it and the cause.
    fn failed(&self, _message: &str) {}
    /// A parameter set has no static state (a wheel lifts off); `message`
    /// names it and the wheel.
    fn no_state(&self, _message: &str) {}
}

/// No progress reports.
pub struct Silent;
impl Progress for Silent {}

/// The solved modes of one parameter set.
#[derive(Clone, Debug)]
pub struct SolvedSet {
    /// Position in `Plan::combinations`.
    pub member: usize,
    /// The modes in the band, by ascending frequency.
    pub eigenvalues: Vec<ComplexEigenvalue>,
    /// Their kinetic energy shares [high rail, low rail, wheelset].
    pub locations: Vec<EnergyShares>,
    /// How the complex step found them.
    pub method: EigenMethod,
}

/// Wall times of a sweep, for the per-step costs.
#[derive(Clone, Debug, Default)]
pub struct SweepTimings {
    /// Each group's `Analysis::run`.
    pub analyses: Vec<Duration>,
    /// How many of them reused the previous group's wheelset reduction.
    pub reused_reductions: usize,
    /// Each group's solves, all parallel solves together (wall).
    pub solves: Vec<Duration>,
    pub total: Duration,
}

/// A finished (or interrupted) sweep.
pub struct SweepOutcome {
    /// Every solved row, in combination order, modes tracked.
    pub table: Table,
    /// One line per parameter set that failed.
    pub failures: Vec<String>,
    /// One line per parameter set with no static state (a wheel lifts off
    /// at its μ): not a failure, a state the model does not have.
    pub no_state: Vec<String>,
    /// Parameter sets not started because `stop` was raised.
    pub skipped: usize,
    /// How many solved sets each method of the complex step solved.
    pub methods: BTreeMap<EigenMethod, usize>,
    pub timings: SweepTimings,
}

/// Solves `plan`, appending each finished parameter set to `stream` (if
/// any). Raising `stop` lets the solves in progress finish and starts no
/// more; the outcome then holds what was finished.
pub fn run(
    plan: &Plan,
    options: SweepOptions,
    stream: Option<&RowStream>,
    stop: &AtomicBool,
    progress: &dyn Progress,
) -> SweepOutcome {
    let started = Instant::now();
    let mut timings = SweepTimings::default();
    let sets = Mutex::new(Vec::with_capacity(plan.combinations.len()));
    let mut group_of = vec![0; plan.combinations.len()];
    for (g, group) in plan.groups.iter().enumerate() {
        for &m in &group.members {
            group_of[m] = g;
        }
    }
    let links = Mutex::new(Links { plan, group_of, waiting: HashMap::new(), pairs: HashMap::new() });
    let failures = Mutex::new(Vec::new());
    let no_state = Mutex::new(Vec::new());
    let fail = |message: String| {
        progress.failed(&message);
        progress.finished();
        failures.lock().unwrap_or_else(|p| p.into_inner()).push(message);
    };
    // Groups that differ only in the track share the wheelset's reduction.
    let components = ComponentCache::default();
    let mut skipped = 0;
    for (g, group) in plan.groups.iter().enumerate() {
        if stop.load(Ordering::Relaxed) {
            skipped += group.members.len();
            continue;
        }
        progress.analysis(g, plan.groups.len());
        let clock = Instant::now();
        let analysis = Analysis::run_timed(&group.scenario, Some(&components), &mut Timings::default());
        timings.analyses.push(clock.elapsed());
        let analysis = match analysis {
            Ok(a) => a,
            Err(e) => {
                for &m in &group.members {
                    fail(format!("{}: {e}", describe(plan, &plan.combinations[m])));
                }
                continue;
            }
        };
        let clock = Instant::now();
        if let Err(e) = keep_series_bases(&analysis, plan, &group.members) {
            for &m in &group.members {
                fail(format!("{}: {e}", describe(plan, &plan.combinations[m])));
            }
            continue;
        }
        let not_started: usize = group
            .members
            .par_iter()
            .map(|&m| {
                if stop.load(Ordering::Relaxed) {
                    return 1;
                }
                let combination = &plan.combinations[m];
                match solve(&analysis, m, combination, options) {
                    Ok((set, vectors)) => {
                        links.lock().unwrap_or_else(|p| p.into_inner()).add(&set, vectors);
                        if let Some(stream) = stream {
                            if let Err(e) = stream.append(&rows(plan, &set, options.zeta, None)) {
                                fail(format!("{}: cannot write the table: {e}", describe(plan, combination)));
                                return 0;
                            }
                        }
                        sets.lock().unwrap_or_else(|p| p.into_inner()).push(set);
                        progress.finished();
                    }
                    Err(AnalysisError::Complex(ComplexError::Statics(e))) => {
                        let message = format!("{}: {e}", describe(plan, combination));
                        progress.no_state(&message);
                        progress.finished();
                        no_state.lock().unwrap_or_else(|p| p.into_inner()).push(message);
                    }
                    Err(e) => fail(format!("{}: {e}", describe(plan, combination))),
                }
                0
            })
            .sum();
        skipped += not_started;
        timings.solves.push(clock.elapsed());
        // Vectors of this group can no longer be compared with anything.
        links.lock().unwrap_or_else(|p| p.into_inner()).waiting.clear();
    }
    let mut sets = sets.into_inner().unwrap_or_else(|p| p.into_inner());
    sets.sort_by_key(|s| s.member);
    let links = links.into_inner().unwrap_or_else(|p| p.into_inner());
    let ids = track(plan, &sets, &links.pairs);
    let rows = sets.iter().zip(&ids).flat_map(|(set, ids)| rows(plan, set, options.zeta, Some(ids))).collect();
    let mut methods = BTreeMap::new();
    for set in &sets {
        *methods.entry(set.method).or_insert(0) += 1;
    }
    timings.total = started.elapsed();
    timings.reused_reductions = components.hits();
    SweepOutcome {
        table: Table { keys: plan.variables.iter().map(|v| v.key.clone()).collect(), rows },
        failures: failures.into_inner().unwrap_or_else(|p| p.into_inner()),
        no_state: no_state.into_inner().unwrap_or_else(|p| p.into_inner()),
        skipped,
        methods,
        timings,
    }
}

/// The damped bases of the damper settings that more than one of a
/// group's steps solve at (a μ or slope line), built before the steps run in
/// parallel; a setting of one step alone takes the dense QR's first request.
fn keep_series_bases(analysis: &Analysis, plan: &Plan, members: &[usize]) -> Result<(), ComplexError> {
    let mut settings: Vec<(Dampers, usize)> = Vec::new();
    for &m in members {
        let d = plan.combinations[m].parameters.damping;
        match settings.iter_mut().find(|(s, _)| *s == d) {
            Some((_, n)) => *n += 1,
            None => settings.push((d, 1)),
        }
    }
    for (d, _) in settings.into_iter().filter(|&(_, n)| n > 1) {
        analysis.stability.keep_damped_base(d)?;
    }
    Ok(())
}

/// The band's modes by ascending frequency, with their modal vectors.
fn solve(
    analysis: &Analysis,
    member: usize,
    c: &Combination,
    options: SweepOptions,
) -> Result<(SolvedSet, Vec<Col<c64>>), AnalysisError> {
    let solution = analysis.solve(&c.parameters, options.band, Shapes::None)?;
    let mut order: Vec<usize> = (0..solution.eigenvalues.len()).collect();
    order.sort_by(|&a, &b| solution.eigenvalues[a].frequency_hz.total_cmp(&solution.eigenvalues[b].frequency_hz));
    let set = SolvedSet {
        member,
        eigenvalues: order.iter().map(|&i| solution.eigenvalues[i]).collect(),
        locations: order.iter().map(|&i| solution.locations[i]).collect(),
        method: solution.method,
    };
    Ok((set, order.iter().map(|&i| solution.modal[i].clone()).collect()))
}

/// MAC links between neighbouring steps of a line that share their normal
/// modes, computed as soon as both steps are solved, so that a modal vector
/// is kept only until its neighbours are done.
struct Links<'a> {
    plan: &'a Plan,
    /// Group of each member of the plan.
    group_of: Vec<usize>,
    /// Modal vectors of the solved sets still waiting for a neighbour.
    waiting: HashMap<usize, (Vec<f64>, Vec<Col<c64>>)>,
    /// For member m: MAC of (mode a of m, mode b of m + 1), the pairs at
    /// least `LINK_THRESHOLD` only.
    pairs: HashMap<usize, HashMap<(usize, usize), f64>>,
}

/// Modes that move more than this fraction in frequency between two steps
/// are not compared (it keeps the MAC work to nearby modes).
const MAC_WINDOW: f64 = 0.2;

impl Links<'_> {
    /// Whether members m and m + 1 are neighbouring steps of one line on
    /// the same normal modes.
    fn neighbours(&self, m: usize) -> bool {
        let c = &self.plan.combinations;
        m + 1 < c.len()
            && self.group_of[m] == self.group_of[m + 1]
            && line(self.plan, &c[m]) == line(self.plan, &c[m + 1])
    }

    fn add(&mut self, set: &SolvedSet, vectors: Vec<Col<c64>>) {
        let m = set.member;
        self.waiting.insert(m, (set.eigenvalues.iter().map(|e| e.frequency_hz).collect(), vectors));
        for left in [m.checked_sub(1), Some(m)].into_iter().flatten() {
            if self.neighbours(left) && !self.pairs.contains_key(&left) {
                if let (Some(a), Some(b)) = (self.waiting.get(&left), self.waiting.get(&(left + 1))) {
                    let links = compare(a, b);
                    self.pairs.insert(left, links);
                }
            }
        }
        let done = |links: &Self, x: usize| {
            let before = x == 0 || !links.neighbours(x - 1) || links.pairs.contains_key(&(x - 1));
            before && (!links.neighbours(x) || links.pairs.contains_key(&x))
        };
        for x in [m.checked_sub(1), Some(m), Some(m + 1)].into_iter().flatten() {
            if self.waiting.contains_key(&x) && done(self, x) {
                self.waiting.remove(&x);
            }
        }
    }
}

/// The MAC of every pair of modes within `MAC_WINDOW` in frequency, kept
/// where at least `LINK_THRESHOLD`.
fn compare(a: &(Vec<f64>, Vec<Col<c64>>), b: &(Vec<f64>, Vec<Col<c64>>)) -> HashMap<(usize, usize), f64> {
    let mut out = HashMap::new();
    for (i, (fa, va)) in a.0.iter().zip(&a.1).enumerate() {
        for (j, (fb, vb)) in b.0.iter().zip(&b.1).enumerate() {
            if (fa - fb).abs() <= MAC_WINDOW * fa.max(*fb) {
                let value = mac(va, vb);
                if value >= LINK_THRESHOLD {
                    out.insert((i, j), value);
                }
            }
        }
    }
    out
}

/// The line of a combination: the combinations that share every value but
/// the last key's.
fn line(plan: &Plan, c: &Combination) -> usize {
    c.index / plan.variables.last().map_or(1, |v| v.values.len())
}

/// `key=value, …` of a combination, for messages.
pub fn describe(plan: &Plan, c: &Combination) -> String {
    let pairs: Vec<String> = plan.variables.iter().zip(&c.values).map(|(v, x)| format!("{}={x}", v.key)).collect();
    pairs.join(", ")
}

fn rows(plan: &Plan, set: &SolvedSet, zeta: f64, ids: Option<&[usize]>) -> Vec<Row> {
    let c = &plan.combinations[set.member];
    set.eigenvalues
        .iter()
        .enumerate()
        .map(|(mode, e)| Row {
            combination: c.index,
            values: c.values.clone(),
            mu: c.parameters.mu,
            slope: c.parameters.slope,
            mode,
            eigenvalue: *e,
            location: Some(set.locations[mode]),
            unstable: e.damping_ratio < zeta,
            mode_id: ids.map(|ids| ids[mode]),
        })
        .collect()
}

/// Branch ids of every solved set (in `sets` order): lines are the sets
/// that share all keys but the last, steps along the last key. Neighbours
/// with MAC links are paired by MAC, others by frequency.
fn track(plan: &Plan, sets: &[SolvedSet], pairs: &HashMap<usize, HashMap<(usize, usize), f64>>) -> Vec<Vec<usize>> {
    let mut ids = vec![Vec::new(); sets.len()];
    let mut start = 0;
    while start < sets.len() {
        let here = line(plan, &plan.combinations[sets[start].member]);
        let end =
            (start..sets.len()).find(|&i| line(plan, &plan.combinations[sets[i].member]) != here).unwrap_or(sets.len());
        let members = &sets[start..end];
        let sizes: Vec<usize> = members.iter().map(|s| s.eigenvalues.len()).collect();
        let line_ids = track_line(&sizes, |s, a, b| {
            let (left, right) = (&members[s - 1], &members[s]);
            match pairs.get(&left.member).filter(|_| right.member == left.member + 1) {
                Some(links) => links.get(&(a, b)).copied().unwrap_or(0.0),
                None => frequency_similarity(left.eigenvalues[a].frequency_hz, right.eigenvalues[b].frequency_hz),
            }
        });
        for (i, line_id) in line_ids.into_iter().enumerate() {
            ids[start + i] = line_id;
        }
        start = end;
    }
    ids
}
