//! `railmodes merge`: joins the tables of a sweep's shards
//! (`sweep --shard K/N`) into one, in combination order, and optionally
//! draws the plots the unsharded sweep would have drawn.

use std::path::{Path, PathBuf};

use clap::Args;

use super::CliError;
use crate::output::create_dir;
use crate::solver::analysis::band::Band;
use crate::study::plot::{plot_all, PlotLabels};
use crate::study::table::merge;

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The shards' tables (modes-shard-K-of-N.csv); one table alone is
    /// sorted (e.g. the file of a killed run).
    #[arg(required = true, value_name = "CSV")]
    pub tables: Vec<PathBuf>,
    /// The merged table to write.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the sweep's plots of the merged table into DIR (created
    /// if missing). The table does not record the sweep's band, threshold or
    /// scenario name: give the sweep's --band, --zeta and --name for the
    /// same plots.
    #[arg(long, value_name = "DIR")]
    pub plots: Option<PathBuf>,
    /// Band of the plots, Hz, as MIN:MAX (the sweep's --band).
    #[arg(long, default_value = "20:1200")]
    pub band: String,
    /// The instability threshold drawn in the plots (the sweep's --zeta).
    #[arg(long, default_value_t = -0.001, allow_negative_numbers = true)]
    pub zeta: f64,
    /// Scenario name in the plot titles (the sweep scenario's `name`).
    #[arg(long, default_value = "merged sweep")]
    pub name: String,
}

pub fn run(args: &MergeArgs) -> Result<(), CliError> {
    let band = Band::parse(&args.band)?;
    let paths: Vec<&Path> = args.tables.iter().map(PathBuf::as_path).collect();
    let table = merge(&paths)?;
    table.write(&args.out)?;
    let sets = table.rows.windows(2).filter(|w| w[0].combination != w[1].combination).count()
        + usize::from(!table.rows.is_empty());
    say!("merged {} tables: {} parameter sets, {} rows -> {}", paths.len(), sets, table.rows.len(), args.out.display());
    if let Some(dir) = &args.plots {
        if table.rows.is_empty() {
            return Err(CliError::argument("--plots:", "the merged table has no rows to plot"));
        }
        create_dir(dir)?;
        let labels = PlotLabels { scenario: args.name.clone(), band, zeta: args.zeta };
        let written = plot_all(dir, &table, &labels)?;
        say!("plots: {}", written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "));
    }
    Ok(())
}
