//! `railmodes sweep`: every combination of the `--vary` values solved (see
//! `crate::study`), written as a table of modes and plotted.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::{BandArgs, CliError, ScenarioArgs};
use crate::output::{create_dir, OutputError};
use crate::solver::scenario::{Scenario, ScenarioError};
use crate::study::plan::{Plan, Shard};
use crate::study::plot::{plot_all, PlotLabels};
use crate::study::sweep::{run as run_sweep, Progress, SweepOptions};
use crate::study::table::RowStream;
use crate::study::vary::parse_all;

#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// A varied scenario key and its values: KEY=a:b:step (a to b inclusive)
    /// or KEY=v1,v2,... (repeatable; the last one varies fastest). `mu` is
    /// friction.mu. Friction and damper keys reuse the normal modes; any
    /// other key needs new ones per value.
    #[arg(long = "vary", value_name = "KEY=SPEC", required = true)]
    pub vary: Vec<String>,
    #[command(flatten)]
    pub band: BandArgs,
    /// Output directory: modes.csv and the plots (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Solve only shard K of N (K from 1), e.g. a job array's task; the
    /// table is then DIR/modes-shard-K-of-N.csv, no plots; join the shards
    /// with `railmodes merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
}

/// The progress bar, fed by the solving threads.
struct Bar(ProgressBar);

impl Progress for Bar {
    fn analysis(&self, group: usize, groups: usize) {
        self.0.set_message(format!("normal modes {}/{groups}", group + 1));
    }
    fn finished(&self) {
        self.0.inc(1);
    }
    fn failed(&self, message: &str) {
        self.0.println(format!("failed: {message}"));
    }
    fn no_state(&self, message: &str) {
        self.0.println(format!("no static state: {message}"));
    }
}

pub fn run(args: &SweepArgs) -> Result<(), CliError> {
    let variables = parse_all(&args.vary)?;
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    let path = &args.scenario.scenario;
    let text = std::fs::read_to_string(path)
        .map_err(|e| ScenarioError::Unreadable { path: path.clone(), cause: e.to_string() })?;
    let base = Scenario::from_toml_str(&text, path, &args.scenario.overrides)?;
    let band = args.band.checked(&base)?;
    let mut plan = Plan::new(&text, path, &args.scenario.overrides, variables, shard)?;
    for group in &mut plan.groups {
        group.scenario.allow_large = args.scenario.force;
    }

    create_dir(&args.out)?;
    let table_path = match shard {
        None => args.out.join("modes.csv"),
        Some(s) => args.out.join(format!("modes-shard-{}-of-{}.csv", s.index, s.count)),
    };
    let stream = RowStream::create(&table_path, &plan.variables.iter().map(|v| v.key.clone()).collect::<Vec<_>>())
        .map_err(|e| OutputError::new(&table_path, e))?;

    let bar = ProgressBar::with_draw_target(
        Some(plan.combinations.len() as u64),
        if args.quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() },
    );
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} parameter sets, {msg}, eta {eta}")
            .expect("the progress template is valid")
            .progress_chars("=> "),
    );
    // First Ctrl-C: no new solves, the finished ones are written out.
    // Second: quit at once; the streamed table holds whole rows only.
    let stop = Arc::new(AtomicBool::new(false));
    {
        let (stop, bar) = (stop.clone(), bar.clone());
        ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            bar.println("interrupted: finishing the solves in progress (Ctrl-C again to quit now)");
        })
        .map_err(|e| CliError::Usage(format!("cannot catch Ctrl-C: {e}")))?;
    }

    let options = SweepOptions { band, zeta: args.band.zeta };
    let outcome = run_sweep(&plan, options, Some(&stream), &stop, &Bar(bar.clone()));
    bar.finish_and_clear();
    outcome.table.write(&table_path)?;
    let solved = plan.combinations.len() - outcome.failures.len() - outcome.no_state.len() - outcome.skipped;
    let unstable = outcome.table.rows.iter().filter(|r| r.unstable).count();
    say!(
        "{solved} of {} parameter sets solved ({} normal-mode analyses, {} on a kept wheelset reduction): {} modes, {unstable} unstable (zeta < {}) -> {}",
        plan.combinations.len(),
        outcome.timings.analyses.len(),
        outcome.timings.reused_reductions,
        outcome.table.rows.len(),
        args.band.zeta,
        table_path.display()
    );
    say!("complex step: {}", outcome.methods.iter().map(|(m, n)| format!("{n} by {m}")).collect::<Vec<_>>().join(", "));
    if let Some(first) = outcome.no_state.first() {
        say!(
            "{} parameter sets have no static state, so no rows (a wheel lifts off at their μ; `railmodes statics` gives the window); first: {first}",
            outcome.no_state.len()
        );
    }
    let t = &outcome.timings;
    let seconds = |d: &[std::time::Duration]| d.iter().map(|d| d.as_secs_f64()).sum::<f64>();
    say!(
        "time: normal modes {:.2} s ({} x {:.2} s), complex solves {:.2} s ({:.3} s per parameter set, {} threads), total {:.2} s",
        seconds(&t.analyses),
        t.analyses.len(),
        seconds(&t.analyses) / t.analyses.len().max(1) as f64,
        seconds(&t.solves),
        seconds(&t.solves) / solved.max(1) as f64,
        rayon::current_num_threads(),
        t.total.as_secs_f64()
    );
    if shard.is_none() && !outcome.table.rows.is_empty() {
        let labels = PlotLabels { scenario: base.name.clone(), band, zeta: args.band.zeta };
        let written = plot_all(&args.out, &outcome.table, &labels)?;
        say!("plots: {}", written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    if outcome.skipped > 0 {
        return Err(CliError::Usage(format!(
            "interrupted: {solved} of {} parameter sets are in {}",
            plan.combinations.len(),
            table_path.display()
        )));
    }
    if let Some(first) = outcome.failures.first() {
        return Err(CliError::Usage(format!(
            "{} parameter sets failed (first: {first}); the others are in {}",
            outcome.failures.len(),
            table_path.display()
        )));
    }
    Ok(())
}
