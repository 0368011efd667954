//! Command-line interface: argument definitions and dispatch.

use clap::{Args, Parser, Subcommand};

use crate::solver::analysis::band::Band;
use crate::solver::scenario::{Scenario, ScenarioError};

pub use error::CliError;

#[derive(Parser, Debug)]
#[command(name = "railmodes", version, about = "Friction-induced unstable vibration modes of a wheelset-track system")]
pub struct Cli {
    /// Without a command: the viewer on the curved scenario at μ = 0.4.
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// The interactive viewer (the default): sliders, live re-solves, mode table, stability map.
    View(view::ViewArgs),
    /// Normal modes of the tied, frictionless wheelset-track system (the paper's step 3).
    Modes(modes::ModesArgs),
    /// The static step alone: normal forces and roll residual over μ, and the μ that closes the balance.
    Statics(statics::StaticsArgs),
    /// Complex eigenvalues with friction coupling (the paper's step 4), unstable modes first.
    Solve(solve::SolveArgs),
    /// The value of a parameter (μ by default) at which the first mode in the band becomes unstable (bisection).
    Threshold(threshold::ThresholdArgs),
    /// Regenerate the comparison with the paper's section 3: a markdown report with plots.
    Paper(paper::PaperArgs),
    /// PNG frames (and a GIF) of one cycle of a complex mode, rendered off-screen.
    Export(export::ExportArgs),
    /// Write the model as an ABAQUS/CalculiX input deck with a *FREQUENCY step.
    ExportInp(export_inp::ExportInpArgs),
    /// Write the mesh and the complex modes as ParaView files (VTU + PVD).
    ExportVtu(export_vtu::ExportVtuArgs),
    /// The complex step's costs side by side: undamped and damped μ re-solves, the dense QR, a damper change, sweep steps.
    Bench(bench::BenchArgs),
    /// Solve every combination of the varied parameters; CSV table and plots.
    Sweep(sweep::SweepArgs),
    /// Join the CSV tables of sweep shards into one.
    Merge(merge::MergeArgs),
}

/// Options shared by every command that reads a scenario.
#[derive(Args, Debug, Clone)]
pub struct ScenarioArgs {
    /// Scenario file (TOML), e.g. assets/curved-r300.toml.
    #[arg(long)]
    pub scenario: String,
    /// Override a scenario value by its dotted key, e.g. --set sleeper.k_v=40e6 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Build the model even where its estimated memory or mode count is
    /// refused (above the available memory, or more normal modes than the limit).
    #[arg(long)]
    pub force: bool,
}

impl ScenarioArgs {
    /// The scenario with its overrides, and `--force` as its size allowance.
    pub fn load(&self) -> Result<Scenario, ScenarioError> {
        let mut scenario = Scenario::load(&self.scenario, &self.overrides)?;
        scenario.allow_large = self.force;
        Ok(scenario)
    }
}

/// The frequency band of the reported modes and the instability threshold,
/// for every command that reports complex modes.
#[derive(Args, Debug, Clone)]
pub struct BandArgs {
    /// Frequency band of the reported modes, Hz, as MIN:MAX.
    #[arg(long, default_value = "20:1200")]
    pub band: String,
    /// A mode is unstable when its effective damping ratio is below this.
    #[arg(long, default_value_t = -0.001, allow_negative_numbers = true)]
    pub zeta: f64,
}

impl BandArgs {
    /// The band as given.
    pub fn parse(&self) -> Result<Band, CliError> {
        Ok(Band::parse(&self.band)?)
    }

    /// The band, checked against the scenario's normal-mode cutoff.
    pub fn checked(&self, scenario: &Scenario) -> Result<Band, CliError> {
        Ok(self.parse()?.within_cutoff(scenario.analysis.cutoff_hz)?)
    }
}

/// Prints a line to stdout. A closed pipe (`railmodes modes ... | head`)
/// ends the program quietly instead of panicking as `println!` would.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write;
        if let Err(e) = writeln!(std::io::stdout().lock(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
    }};
}

mod bench;
mod error;
mod export;
mod export_inp;
mod export_vtu;
mod merge;
mod modes;
mod paper;
mod solve;
mod statics;
mod sweep;
mod threshold;
mod view;

/// Runs a parsed command; every failure is one line for the user.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command.unwrap_or_else(|| Command::View(view::ViewArgs::defaults())) {
        Command::View(args) => view::run(&args),
        Command::Modes(args) => modes::run(&args),
        Command::Solve(args) => solve::run(&args),
        Command::Statics(args) => statics::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Threshold(args) => threshold::run(&args),
        Command::Paper(args) => paper::run(&args),
        Command::Export(args) => export::run(&args),
        Command::ExportInp(args) => export_inp::run(&args),
        Command::ExportVtu(args) => export_vtu::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Merge(args) => merge::run(&args),
    }
}
