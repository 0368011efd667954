//! `railmodes merge`: joins the tables of a sweep's shards
//! (`sweep --shard K/N`) into one, in combination order.

use std::path::{Path, PathBuf};

use clap::Args;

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
}

pub fn run(args: &MergeArgs) -> Result<(), String> {
    let paths: Vec<&Path> = args.tables.iter().map(PathBuf::as_path).collect();
    let table = merge(&paths).map_err(|e| e.to_string())?;
    table.write(&args.out).map_err(|e| e.to_string())?;
    let sets = table.rows.windows(2).filter(|w| w[0].combination != w[1].combination).count() + usize::from(!table.rows.is_empty());
    say!("merged {} tables: {} parameter sets, {} rows -> {}", paths.len(), sets, table.rows.len(), args.out.display());
    Ok(())
}
