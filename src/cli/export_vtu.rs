//! `railmodes export-vtu`: the model and the complex modes of a band as
//! ParaView files (see `crate::export::vtu` and docs/formats.md).

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::modes::print_model;
use super::{BandArgs, ScenarioArgs};
use crate::export::vtu::export_vtu;
use crate::output::check_writable;
use crate::solver::analysis::{Analysis, Shapes};
use crate::solver::scenario::Scenario;
use crate::solver::stability::SolveParameters;
use crate::solver::timings::Timings;

#[derive(Args, Debug)]
pub struct ExportVtuArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub band: BandArgs,
    /// Which modes of the band get a file.
    #[arg(long, value_enum, default_value_t = ModeChoice::Unstable)]
    pub modes: ModeChoice,
    /// Output directory (new or empty): mesh.vtu, mode_NNN.vtu, modes.pvd.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModeChoice {
    Unstable,
    All,
}

pub fn run(args: &ExportVtuArgs) -> Result<(), String> {
    let scenario = Scenario::load(&args.scenario.scenario, &args.scenario.overrides).map_err(|e| e.to_string())?;
    let band = args.band.checked(&scenario)?;
    // The output is checked before the solve, not after a minute of work.
    let out = &args.out;
    if out.read_dir().is_ok_and(|mut entries| entries.next().is_some()) {
        return Err(format!("--out {}: the directory is not empty (the files go into a new or empty one)", out.display()));
    }
    if !out.exists() {
        check_writable(out).map_err(|e| e.to_string())?;
    }
    let analysis = Analysis::run(&scenario, &mut Timings::default()).map_err(|e| e.to_string())?;
    print_model(&analysis.model);
    let parameters = SolveParameters::from_scenario(&scenario);
    let shapes = match args.modes {
        ModeChoice::Unstable => Shapes::Unstable(args.band.zeta),
        ModeChoice::All => Shapes::All,
    };
    let solution = analysis.solve(&parameters, band, shapes, &mut Timings::default()).map_err(|e| e.to_string())?;
    let written = export_vtu(&analysis.model, &solution.modes, &parameters, out).map_err(|e| e.to_string())?;
    let total = solution.eigenvalues.len();
    let which = match args.modes {
        ModeChoice::Unstable => format!("the {} unstable (zeta < {}) of the {total}", written.modes.len(), args.band.zeta),
        ModeChoice::All => format!("all {total}"),
    };
    say!(
        "wrote the mesh and {which} modes in {}-{} Hz ({} points, {} cells per file) into {}; open {} in ParaView",
        band.0,
        band.1,
        written.points,
        written.cells,
        out.display(),
        written.collection.display()
    );
    Ok(())
}
