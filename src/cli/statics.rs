//! `railmodes statics`: the static step alone (no mesh, no modes): the normal
//! forces and the roll residual over a range of μ, where the static state
//! exists, and the μ at which the scenario's loads and angles close all
//! three balance equations (`crate::solver::model::statics`).

use clap::Args;

use super::{CliError, ScenarioArgs};
use crate::solver::model::static_problem;
use crate::solver::model::statics::{JournalLoads, ROLL_TOLERANCE};

#[derive(Args, Debug)]
pub struct StaticsArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The friction coefficients to scan, LOW:HIGH.
    #[arg(long, value_name = "LOW:HIGH", default_value = "0:1")]
    pub mu_range: String,
    /// Rows of the scan table.
    #[arg(long, default_value_t = 11)]
    pub steps: usize,
}

pub fn run(args: &StaticsArgs) -> Result<(), CliError> {
    let bad =
        || CliError::argument("--mu-range", format!("expects LOW:HIGH with 0 <= LOW < HIGH, got `{}`", args.mu_range));
    let (low, high) = args.mu_range.split_once(':').ok_or_else(bad)?;
    let (low, high): (f64, f64) = (low.trim().parse().map_err(|_| bad())?, high.trim().parse().map_err(|_| bad())?);
    if !(low.is_finite() && high.is_finite() && 0.0 <= low && low < high) {
        return Err(bad());
    }
    // A table longer than this is no table to read; and a typo (1e12 rows)
    // would print for hours.
    const MAX_STEPS: usize = 100_000;
    if !(2..=MAX_STEPS).contains(&args.steps) {
        return Err(CliError::argument("--steps", format!("must lie in 2..={MAX_STEPS}, got {}", args.steps)));
    }
    let scenario = args.scenario.load()?;
    let problem = static_problem(&scenario)?;
    let loads = JournalLoads::from_scenario(&scenario);
    say!("scenario {}: contact angles {} / {} deg, journal loads F_SV {:?} N, F_SL {:?} N (positive towards the high rail)",
        scenario.name, scenario.contact.left_deg, scenario.contact.right_deg, loads.vertical, loads.lateral);
    for (i, side) in ["left (high rail)", "right (low rail)"].iter().enumerate() {
        let (p, f) = (problem.contact_points[i], &problem.frames[i]);
        say!(
            "  contact {side}: point ({:.4}, {:.4}, {:.4}) m, normal ({:.4}, {:.4}, {:.4}), friction on wheel ({:.4}, {:.4}, {:.4})",
            p.x, p.y, p.z, f.normal.x, f.normal.y, f.normal.z, f.friction.x, f.friction.y, f.friction.z
        );
    }
    say!("\n{:>8} {:>12} {:>12} {:>14} {:>10}", "mu", "N_L [N]", "N_R [N]", "roll [N m]", "roll [%]");
    for k in 0..args.steps {
        let mu = low + (high - low) * k as f64 / (args.steps - 1) as f64;
        match problem.solve(mu, &loads) {
            Ok(f) => say!(
                "{mu:>8.4} {:>12.1} {:>12.1} {:>14.1} {:>10.2}",
                f.normal[0],
                f.normal[1],
                f.unbalanced_roll_moment,
                100.0 * f.roll_residual
            ),
            Err(e) => say!("{mu:>8.4}  {e}"),
        }
    }
    let windows = problem.admissible(&loads, low, high);
    let shown: Vec<String> = windows.iter().map(|(a, b)| format!("{a:.4}:{b:.4}")).collect();
    say!(
        "\nthe static state exists (both wheels pressed on their rails) for mu in {}",
        if shown.is_empty() { "none of the range".into() } else { shown.join(", ") }
    );
    let closures = problem.closures(&loads, low, high);
    if closures.is_empty() {
        say!("no mu in {low}:{high} closes the roll balance: these loads and angles are not a static state");
    }
    for mu in closures {
        let state = problem.solve(mu, &loads).map_or_else(
            |e| format!(" ({e})"),
            |f| format!(" (N_L = {:.1} N, N_R = {:.1} N)", f.normal[0], f.normal[1]),
        );
        say!(
            "all three balance equations close at mu = {mu:.4}{state}; the roll warning tolerance is {:.0} %",
            100.0 * ROLL_TOLERANCE
        );
    }
    Ok(())
}
