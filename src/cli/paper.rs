//! `railmodes paper`: reruns the paper's section 3 and writes the comparison report
//! (`crate::study::paper`).

use std::path::PathBuf;

use clap::Args;

use super::CliError;
use crate::study::paper::{write_report, PaperOptions};

#[derive(Args, Debug)]
pub struct PaperArgs {
    /// The report's directory: README.md and the PNG plots (replaced whole).
    #[arg(long, value_name = "DIR", default_value = "docs/paper-comparison")]
    pub out: PathBuf,
    /// Directory holding the scenarios curved-r300.toml, curved-r300-damped.toml, straight.toml.
    #[arg(long, default_value = "assets")]
    pub assets: PathBuf,
    /// Override a value in every scenario (e.g. a coarse mesh for a quick
    /// check; the committed report uses none).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

pub fn run(args: &PaperArgs) -> Result<(), CliError> {
    let options =
        PaperOptions { out: args.out.clone(), assets: args.assets.clone(), overrides: args.overrides.clone() };
    let report = write_report(&options, &mut |line| say!("{line}"))?;
    say!(
        "wrote {}/README.md and its plots ({} normal-mode analyses, {} of them on a kept wheelset reduction) in {:.0} s",
        args.out.display(),
        report.analyses,
        report.reused_reductions,
        report.seconds
    );
    let analyses: f64 = report.analysis_stages.iter().map(|(_, d)| d.as_secs_f64()).sum();
    let stages: Vec<String> =
        report.analysis_stages.iter().map(|(name, d)| format!("{name} {:.1} s", d.as_secs_f64())).collect();
    say!("the normal-mode analyses took {analyses:.0} s of it: {}", stages.join(", "));
    Ok(())
}
