//! `railmodes threshold`: the value of a scenario key at which the first
//! mode in the band becomes unstable, by bisection (`study::threshold`).

use clap::Args;

use super::{BandArgs, CliError, ScenarioArgs};
use crate::solver::analysis::cache::AnalysisCache;
use crate::solver::scenario::keys::Role;
use crate::solver::scenario::{Scenario, ScenarioError};
use crate::study::threshold::Search;

#[derive(Args, Debug)]
pub struct ThresholdArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The scenario key to bisect: `mu` or any numeric key `sweep --vary`
    /// takes. Friction and damper keys reuse one set of normal modes (a
    /// complex solve per step, seconds); any other key (stiffness, angle,
    /// mesh, ...) builds a new model and solves new normal modes per step
    /// (minutes on the full model).
    #[arg(long, default_value = "mu")]
    pub param: String,
    /// Search interval LOW:HIGH; either end may be the stable one (both are
    /// solved first). Default 0:0.8 for mu; required for any other key.
    #[arg(long, value_name = "LOW:HIGH")]
    pub range: Option<String>,
    /// Width of the final bracket, in the key's units [default: 1/1000 of
    /// the range].
    #[arg(long)]
    pub tolerance: Option<f64>,
    #[command(flatten)]
    pub band: BandArgs,
}

/// `LOW:HIGH`, two finite numbers with LOW < HIGH.
fn parse_range(text: &str) -> Result<(f64, f64), CliError> {
    let bad = || CliError::argument("--range", format!("expects LOW:HIGH with LOW < HIGH, got `{text}`"));
    let (lo, hi) = text.split_once(':').ok_or_else(bad)?;
    let (lo, hi): (f64, f64) = (lo.trim().parse().map_err(|_| bad())?, hi.trim().parse().map_err(|_| bad())?);
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(bad());
    }
    Ok((lo, hi))
}

pub fn run(args: &ThresholdArgs) -> Result<(), CliError> {
    let range = match (&args.range, args.param.as_str()) {
        (Some(text), _) => parse_range(text)?,
        (None, "mu" | "friction.mu") => (0.0, 0.8),
        (None, key) => return Err(CliError::argument("--param", format!("{key} needs --range LOW:HIGH"))),
    };
    let tolerance = args.tolerance.unwrap_or(1e-3 * (range.1 - range.0));
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(CliError::argument("--tolerance", format!("must be a positive number, got {tolerance}")));
    }
    // Each halving is a solve: finer than this is past what ζ's accuracy
    // (and the number of solves a user waits for) can resolve.
    let finest = 1e-9 * (range.1 - range.0).abs();
    if tolerance < finest {
        return Err(CliError::argument(
            "--tolerance",
            format!("must be at least 1e-9 of the range, {finest:e}, got {tolerance:e}"),
        ));
    }
    let path = &args.scenario.scenario;
    let text = std::fs::read_to_string(path)
        .map_err(|e| ScenarioError::Unreadable { path: path.clone(), cause: e.to_string() })?;
    let base = Scenario::from_toml_str(&text, path, &args.scenario.overrides)?;
    let band = args.band.checked(&base)?;
    let search = Search {
        allow_large: args.scenario.force,
        ..Search::new(&text, path, &args.scenario.overrides, &args.param, band, args.band.zeta)
    };
    let cost = match search.role() {
        Role::Solve => "one set of normal modes, a complex solve per step",
        Role::Structural => "a structural key: new normal modes per step",
    };
    say!("bisecting {} in {}:{} to {tolerance:e} ({cost}) ...", search.key, range.0, range.1);
    // One analysis kept: a structural key never returns to a value.
    let found = search.find(range, tolerance, &mut AnalysisCache::new(1))?;
    if found.searched != range {
        say!(
            "searched {} in {}:{} only: the static state exists there (a wheel lifts off outside it)",
            search.key,
            found.searched.0,
            found.searched.1
        );
    }
    let t = &found.threshold;
    let m = &t.mode;
    say!(
        "threshold {} in {}: stable at {}, unstable at {} ({} complex solves, {} normal-mode solves)",
        search.key,
        t.interval(t.decimals()),
        t.stable,
        t.unstable,
        t.solves,
        found.normal_mode_solves
    );
    say!("complex step: {}", found.methods.iter().map(|(m, n)| format!("{n} by {m}")).collect::<Vec<_>>().join(", "));
    say!(
        "first unstable mode at {} = {}: f {:.3} Hz, zeta {:.5} (< {}), wavelength {:.5} m",
        search.key,
        t.unstable,
        m.frequency_hz,
        m.damping_ratio,
        args.band.zeta,
        m.wavelength
    );
    Ok(())
}
