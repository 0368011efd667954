//! `railmodes export-vtu`: the model and the complex modes of a band as
//! ParaView files (see `crate::export::vtu` and docs/formats.md).

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::modes::print_model;
use super::{BandArgs, CliError, ScenarioArgs};
use crate::export::vtu::export_vtu;
use crate::output::check_writable;
use crate::solver::analysis::cache::AnalysisCache;
use crate::solver::analysis::timings::Timings;
use crate::solver::analysis::Shapes;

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

pub fn run(args: &ExportVtuArgs) -> Result<(), CliError> {
    let scenario = args.scenario.load()?;
    let band = args.band.checked(&scenario)?;
    // The output is checked before the solve, not after a minute of work.
    let out = &args.out;
    if out.read_dir().is_ok_and(|mut entries| entries.next().is_some()) {
        return Err(CliError::argument(
            "--out",
            format!("{}: the directory is not empty (the files go into a new or empty one)", out.display()),
        ));
    }
    if !out.exists() {
        check_writable(out)?;
    }
    let shapes = match args.modes {
        ModeChoice::Unstable => Shapes::Unstable(args.band.zeta),
        ModeChoice::All => Shapes::All,
    };
    let solved = AnalysisCache::new(1).solve(&scenario, band, shapes, &mut Timings::default())?;
    let (model, solution) = (&solved.analysis.model, &solved.solution);
    print_model(model);
    let written = export_vtu(model, &solution.modes, &solution.parameters, out)?;
    let total = solution.eigenvalues.len();
    let which = match args.modes {
        ModeChoice::Unstable => {
            format!("the {} unstable (zeta < {}) of the {total}", written.modes.len(), args.band.zeta)
        }
        ModeChoice::All => format!("all {total}"),
    };
    say!(
        "wrote the mesh and {which} modes in {}-{} Hz ({} points, {} cells per file) into {}; open {} in ParaView",
        band.low(),
        band.high(),
        written.points,
        written.cells,
        out.display(),
        written.collection.display()
    );
    Ok(())
}
