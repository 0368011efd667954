//! `railmodes bench`: the complex step's costs side by side in one run, on
//! one set of normal modes (so the ratios compare like with like on a
//! shared, noisy machine): the undamped μ re-solve, the damped μ re-solve by
//! the damped secular equation, the damped dense QR, a damper change (the
//! first request at new dampers: a dense QR; the second: their base built),
//! and the per-step cost of a sweep (eigenpairs, as `sweep` needs for
//! its MAC tracking). Medians of interleaved repeats, with the method each
//! path took.

use std::time::{Duration, Instant};

use clap::Args;

use super::{BandArgs, CliError, ScenarioArgs};
use crate::solver::analysis::friction::ComplexError;
use crate::solver::analysis::stability::{EigenMethod, SolveParameters, Stability};
use crate::solver::analysis::timings::Timings;
use crate::solver::analysis::{Analysis, AnalysisError};
use crate::solver::model::assembly::Dampers;
use crate::solver::numerics::qep::diagonal::BASE_RESIDUAL;
use crate::solver::numerics::qep::quadratic_eigenvalues;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// The scenario whose normal modes every path shares; its dampers are
    /// the damped paths' (the curved damped one by default).
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub band: BandArgs,
    /// Repeats of every path (interleaved; the median is reported).
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
}

/// One timed path: its name, the wall time and the method of each repeat
/// (None: the dense QR itself).
struct Path {
    name: &'static str,
    times: Vec<Duration>,
    methods: Vec<Option<EigenMethod>>,
}

impl Path {
    fn median(&self) -> f64 {
        let mut t: Vec<f64> = self.times.iter().map(Duration::as_secs_f64).collect();
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    }

    /// The methods the repeats took, each with how many took it (a
    /// fallback in any repeat shows).
    fn methods(&self) -> String {
        let mut counts: Vec<(Option<EigenMethod>, usize)> = Vec::new();
        for &m in &self.methods {
            match counts.iter_mut().find(|(seen, _)| *seen == m) {
                Some((_, n)) => *n += 1,
                None => counts.push((m, 1)),
            }
        }
        let name = |m: Option<EigenMethod>| m.map_or("dense QR".to_string(), |m| format!("{m:?}"));
        match counts.as_slice() {
            [(m, _)] => name(*m),
            _ => counts.iter().map(|&(m, n)| format!("{} ×{n}", name(m))).collect::<Vec<_>>().join(", "),
        }
    }

    fn range(&self) -> (f64, f64) {
        let t = self.times.iter().map(Duration::as_secs_f64);
        (t.clone().fold(f64::INFINITY, f64::min), t.fold(0.0, f64::max))
    }
}

pub fn run(args: &BenchArgs) -> Result<(), CliError> {
    if args.repeats == 0 {
        return Err(CliError::argument("--repeats", "must be at least 1"));
    }
    let scenario = args.scenario.load()?;
    let band = args.band.checked(&scenario)?;
    let damped = SolveParameters::from_scenario(&scenario);
    if damped.damping == Dampers::NONE {
        return Err(CliError::argument(
            "--scenario",
            format!("{} has no damper: the damped paths need one (e.g. assets/curved-r300-damped.toml)", scenario.name),
        ));
    }
    let undamped = SolveParameters { damping: Dampers::NONE, ..damped };
    let mut timings = Timings::default();
    say!("normal modes of {} (once) ...", scenario.name);
    let analysis = Analysis::run_timed(&scenario, None, &mut timings)?;
    let stability = &analysis.stability;
    say!(
        "{} normal modes; timing {} repeats of each path, μ moving each repeat\n",
        analysis.normal.frequencies_hz().len(),
        args.repeats
    );

    // A damper change each repeat: the damped coefficients scaled, so that
    // no kept base serves it (up for the eigenvalues, down for the eigenpairs).
    let rescaled = |r: usize, sign: f64| {
        let mut d = damped.damping;
        for (group, c) in damped.damping.iter() {
            d[group] = c * (1.0 + sign * 0.01 * (r + 1) as f64);
        }
        d
    };
    let mut paths: Vec<Path> = [
        "undamped μ re-solve, band eigenvalues",
        "undamped sweep step, band eigenpairs",
        "damped μ re-solve, band eigenvalues",
        "damped sweep step, band eigenpairs",
        "damped dense QR, all eigenvalues",
        "damper change, band eigenvalues",
        "damper change, band eigenpairs",
        "second request at new dampers (base built)",
    ]
    .into_iter()
    .map(|name| Path { name, times: Vec::new(), methods: Vec::new() })
    .collect();
    // Build the kept damped base (its one dense QR with vectors), as a μ
    // sweep does first; the damper-change paths time new dampers every
    // repeat: their first request (a dense QR) and, for the eigenvalues,
    // the second one, which builds their base.
    stability.keep_damped_base(damped.damping).map_err(AnalysisError::from)?;
    for r in 0..args.repeats {
        let mu = damped.mu * (0.9 + 0.2 * r as f64 / args.repeats as f64);
        let (u, d) = (SolveParameters { mu, ..undamped }, SolveParameters { mu, ..damped });
        let changed = SolveParameters { damping: rescaled(r, 1.0), ..d };
        let changed_pairs = SolveParameters { damping: rescaled(r, -1.0), ..d };
        time(&mut paths[0], || stability.band_eigenvalues(&u, band).map(|b| Some(b.method)))
            .map_err(AnalysisError::from)?;
        time(&mut paths[1], || stability.eigenpairs(&u, band).map(|p| Some(p.method))).map_err(AnalysisError::from)?;
        time(&mut paths[2], || stability.band_eigenvalues(&d, band).map(|b| Some(b.method)))
            .map_err(AnalysisError::from)?;
        time(&mut paths[3], || stability.eigenpairs(&d, band).map(|p| Some(p.method))).map_err(AnalysisError::from)?;
        time(&mut paths[4], || dense_values(stability, &d)).map_err(AnalysisError::from)?;
        time(&mut paths[5], || stability.band_eigenvalues(&changed, band).map(|b| Some(b.method)))
            .map_err(AnalysisError::from)?;
        time(&mut paths[6], || stability.eigenpairs(&changed_pairs, band).map(|p| Some(p.method)))
            .map_err(AnalysisError::from)?;
        time(&mut paths[7], || stability.band_eigenvalues(&changed, band).map(|b| Some(b.method)))
            .map_err(AnalysisError::from)?;
    }
    if let Some(pencil) = stability.kept_damped_pencil(&damped) {
        let (repaired, seconds) = pencil.repaired_vectors();
        say!(
            "damped base: {repaired} of its {} QR vectors recomputed by inverse iteration ({:.2} s of its build; residual above {:e})\n",
            pencil.base_size(),
            seconds.as_secs_f64(),
            BASE_RESIDUAL
        );
    }
    say!("{:<46} {:>10} {:>21}  method", "path", "median [s]", "min–max [s]");
    for p in &paths {
        let (low, high) = p.range();
        say!("{:<46} {:>10.4} {:>10.4}–{:<10.4}  {}", p.name, p.median(), low, high, p.methods());
    }
    let ratio = |a: usize, b: usize| paths[a].median() / paths[b].median();
    say!("\nratios of medians:");
    say!("  damped / undamped μ re-solve (eigenvalues): {:.2}", ratio(2, 0));
    say!("  damped / undamped sweep step (eigenpairs):  {:.2}", ratio(3, 1));
    say!("  damped dense QR / damped μ re-solve:        {:.2}", ratio(4, 2));
    say!("  damper change / damped μ re-solve:          {:.2}", ratio(5, 2));
    say!("  damper change, eigenpairs / eigenvalues:    {:.2}", ratio(6, 5));
    Ok(())
}

/// Times one repeat of a path and keeps the method it reports.
fn time<E>(path: &mut Path, f: impl FnOnce() -> Result<Option<EigenMethod>, E>) -> Result<(), E> {
    let clock = Instant::now();
    let method = f()?;
    path.times.push(clock.elapsed());
    path.methods.push(method);
    Ok(())
}

/// The dense QR of the whole damped pencil (what every damped step cost
/// before the damped secular path).
fn dense_values(stability: &Stability, params: &SolveParameters) -> Result<Option<EigenMethod>, ComplexError> {
    quadratic_eigenvalues(&stability.pencil(params)?)?;
    Ok(None)
}
