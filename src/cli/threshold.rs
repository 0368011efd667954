//! `railmodes threshold`: the friction coefficient at which the first mode in
//! the band becomes unstable, by bisection.

use clap::Args;

use super::solve::{band_for, parse_band};
use super::ScenarioArgs;
use crate::solver::analysis::Analysis;
use crate::solver::scenario::Scenario;
use crate::solver::stability::SolveParameters;
use crate::solver::threshold::bisect;
use crate::solver::timings::Timings;

#[derive(Args, Debug)]
pub struct ThresholdArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The parameter to bisect (only `mu`, the friction coefficient, for now).
    #[arg(long, default_value = "mu")]
    pub param: String,
    /// Search interval as LOW:HIGH (stable at LOW, unstable at HIGH).
    #[arg(long, default_value = "0:0.8")]
    pub range: String,
    /// Width of the final bracket.
    #[arg(long, default_value_t = 1e-3)]
    pub tolerance: f64,
    /// Frequency band, Hz, as MIN:MAX.
    #[arg(long, default_value = "20:1200")]
    pub band: String,
    /// A mode is unstable when its effective damping ratio is below this.
    #[arg(long, default_value_t = -0.001, allow_negative_numbers = true)]
    pub zeta: f64,
}

pub fn run(args: &ThresholdArgs) -> Result<(), String> {
    if args.param != "mu" {
        return Err(format!("--param `{}` is not supported; supported: mu", args.param));
    }
    let range = parse_band(&args.range)
        .map_err(|_| format!("--range expects LOW:HIGH with 0 <= LOW < HIGH, got `{}`", args.range))?;
    if !(args.tolerance.is_finite() && args.tolerance > 0.0) {
        return Err(format!("--tolerance must be a positive number, got {}", args.tolerance));
    }
    let scenario = Scenario::load(&args.scenario.scenario, &args.scenario.overrides).map_err(|e| e.to_string())?;
    let band = band_for(&args.band, &scenario)?;
    let analysis = Analysis::run(&scenario, &mut Timings::default()).map_err(|e| e.to_string())?;
    let base = SolveParameters::from_scenario(&scenario);
    let found = bisect(&analysis.stability, |mu| SolveParameters { mu, ..base }, range, band, args.zeta, args.tolerance)
        .map_err(|e| e.to_string())?;
    let m = &found.mode;
    say!(
        "threshold mu_c in ({:.4}, {:.4}] ({} solves): first unstable mode {:.3} Hz, zeta {:.5} at mu = {:.4} (zeta < {})",
        found.below,
        found.above,
        found.solves,
        m.frequency_hz,
        m.damping_ratio,
        found.above,
        args.zeta
    );
    Ok(())
}
