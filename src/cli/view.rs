//! `railmodes view` (and `railmodes` with no command): the interactive viewer.

use std::path::PathBuf;

use clap::{Args, Parser};

use super::{BandArgs, CliError};

#[derive(Args, Debug)]
pub struct ViewArgs {
    /// Scenario file (TOML) to open.
    #[arg(long, default_value = "assets/curved-r300.toml")]
    pub scenario: String,
    /// Override a scenario value by its dotted key (repeatable), as for `solve`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    #[command(flatten)]
    pub band: BandArgs,
    /// Start in presentation mode (large fonts, panels hidden).
    #[arg(long)]
    pub presentation: bool,
    /// Start in the teaching preset: presentation mode with the
    /// two-degree-of-freedom friction model below the full model.
    #[arg(long)]
    pub teaching: bool,
    /// Automation and measurement: after the first solution, change μ, draw
    /// some frames, save a screenshot to FILE, print the frame rate and the
    /// re-solve latency, and close.
    #[arg(long, value_name = "FILE")]
    pub benchmark: Option<PathBuf>,
    /// Frames drawn by --benchmark before the screenshot.
    #[arg(long, default_value_t = 60)]
    pub benchmark_frames: usize,
}

impl ViewArgs {
    /// The options' defaults, for `railmodes` without a command.
    pub fn defaults() -> ViewArgs {
        #[derive(Parser)]
        struct Only {
            #[command(flatten)]
            view: ViewArgs,
        }
        Only::parse_from(["railmodes"]).view
    }
}

pub fn run(args: &ViewArgs) -> Result<(), CliError> {
    let band = args.band.parse()?;
    #[cfg(feature = "viewer")]
    {
        use crate::viewer::{Benchmark, ViewerOptions};
        crate::viewer::run(ViewerOptions {
            scenario_path: args.scenario.clone(),
            overrides: args.overrides.clone(),
            band: (band.low(), band.high()),
            zeta: args.band.zeta,
            presentation: args.presentation,
            teaching: args.teaching,
            benchmark: args.benchmark.clone().map(|screenshot| Benchmark { screenshot, frames: args.benchmark_frames }),
        })
        .map_err(CliError::Usage)
    }
    #[cfg(not(feature = "viewer"))]
    {
        let _ = band;
        Err(CliError::Usage(
            "this railmodes was built without the viewer (cargo feature `viewer`); \
             headless: `railmodes solve`, `railmodes export`, `railmodes --help`"
                .into(),
        ))
    }
}
