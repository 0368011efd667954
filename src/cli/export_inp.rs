//! `railmodes export-inp`: the model as an ABAQUS / CalculiX input deck with
//! a *FREQUENCY step (see `crate::export::inp` and docs/calculix.md).

use std::path::PathBuf;

use clap::Args;

use super::{CliError, ScenarioArgs};
use crate::export::inp::{export_inp, DeckOptions};
use crate::output::check_writable;
use crate::solver::model::Model;

#[derive(Args, Debug)]
pub struct ExportInpArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// The deck to write, e.g. model.inp (run it with `ccx model`).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Only the wheelset on its primary suspension: no rails, no contact ties
    /// (the deck that ccx solves exactly as railmodes does).
    #[arg(long)]
    pub wheelset_only: bool,
    /// Number of eigenfrequencies the *FREQUENCY step asks for.
    #[arg(long, default_value_t = 30)]
    pub modes: usize,
}

pub fn run(args: &ExportInpArgs) -> Result<(), CliError> {
    let options = DeckOptions { wheelset_only: args.wheelset_only, modes: args.modes };
    options.validate()?;
    check_writable(&args.out)?;
    let scenario = args.scenario.load()?;
    let model = Model::build(&scenario)?;
    let summary = export_inp(&model, &args.out, &options)?;
    say!(
        "input deck written to {}: {} nodes, {} elements, {} equations{}",
        args.out.display(),
        summary.nodes,
        summary.elements,
        summary.equations,
        if args.wheelset_only { " (wheelset on its primary suspension only)" } else { "" }
    );
    Ok(())
}
