//! What several test modules share: the `railmodes` binary run as a user runs
//! it, from the repository root.

use std::process::{Command, Output};

/// Runs `railmodes` with `args` from the repository root and waits for it.
pub fn railmodes(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_railmodes")).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap()
}
