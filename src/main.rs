//! The `railmodes` command line.

use std::process::ExitCode;

use clap::error::ErrorKind;
use clap::Parser;

fn main() -> ExitCode {
    private_runtime_dir();
    let cli = match railmodes::cli::Cli::try_parse() {
        Ok(cli) => cli,
        // Help and version are not errors; clap prints them and exits 0.
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => e.exit(),
        // A usage error is one line and exit code 1, as every other bad input:
        // its first paragraph joined (a missing argument's name is on the second
        // line), without the tip and the usage that clap adds below.
        Err(e) => {
            let text = e.render().to_string();
            let first: Vec<&str> = text.lines().map(str::trim).take_while(|line| !line.is_empty()).collect();
            eprintln!("{} (see --help)", first.join(" "));
            return ExitCode::FAILURE;
        }
    };
    match railmodes::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Mesa's software Vulkan (lavapipe) probes for a Wayland display and, with
/// no `XDG_RUNTIME_DIR` (a bare ssh or container session), prints an
/// "error:" line of its own to stderr even when the render succeeds. Give it a
/// private directory, as a login session would; done first, before any
/// thread starts, since the environment is process-wide.
fn private_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    use std::os::unix::fs::{DirBuilderExt, MetadataExt};
    let user = std::env::var("USER").unwrap_or_else(|_| "user".into());
    let dir = std::env::temp_dir().join(format!("railmodes-runtime-{user}"));
    let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
    // Ours and closed to others (another user could have made it first):
    // /proc/self belongs to this process's user.
    let me = std::fs::metadata("/proc/self").map(|m| m.uid()).ok();
    let private = std::fs::metadata(&dir).is_ok_and(|m| m.is_dir() && Some(m.uid()) == me && m.mode() & 0o077 == 0);
    if private {
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}
