//! `railmodes solve`: the complex eigenvalues of the friction-coupled system
//! in a frequency band, unstable modes first, with their wavelength, where
//! they live and the normal force fluctuation they cause.

use std::path::Path;

use clap::{Args, ValueEnum};

use super::modes::{print_model, print_statics};
use super::{BandArgs, CliError, ScenarioArgs};
use crate::export::{export_matrices, export_reduced_system, solution_csv, solution_json};
use crate::output::{check_dir_creatable, check_writable};
use crate::solver::analysis::cache::AnalysisCache;
use crate::solver::analysis::timings::Timings;
use crate::solver::analysis::{Analysis, ComplexSolution, Shapes};

#[derive(Args, Debug)]
pub struct SolveArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub band: BandArgs,
    /// Which modes get complex shapes, energy shares and normal force
    /// fluctuations (each an expansion of its modal vector to every DOF).
    #[arg(long, value_enum, default_value_t = ShapeChoice::Unstable)]
    pub shapes: ShapeChoice,
    /// Write the solution (modes, shapes on the model's DOFs, geometry) as JSON.
    #[arg(long, value_name = "FILE")]
    pub json: Option<String>,
    /// Write the table of modes in the band as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<String>,
    /// Write K, M, C, the projected and the full reduced M_r, C_r, K_r
    /// (Matrix Market) and their description into DIR.
    #[arg(long, value_name = "DIR")]
    pub export_matrices: Option<String>,
    /// Print the wall time of each stage.
    #[arg(long)]
    pub timings: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ShapeChoice {
    None,
    Unstable,
    All,
}

pub fn run(args: &SolveArgs) -> Result<(), CliError> {
    let mut timings = Timings::default();
    let scenario = args.scenario.load()?;
    let band = args.band.checked(&scenario)?;
    // Output paths are checked before the solve, not after a minute of work.
    for path in [&args.json, &args.csv].into_iter().flatten() {
        check_writable(Path::new(path))?;
    }
    if let Some(dir) = &args.export_matrices {
        check_dir_creatable(Path::new(dir))?;
    }
    let shapes = match args.shapes {
        ShapeChoice::None => Shapes::None,
        ShapeChoice::Unstable => Shapes::Unstable(args.band.zeta),
        ShapeChoice::All => Shapes::All,
    };
    let solved = AnalysisCache::new(1).solve(&scenario, band, shapes, &mut timings)?;
    let (analysis, solution) = (&*solved.analysis, &solved.solution);
    print_model(&analysis.model);
    print_statics(&solution.statics, &scenario);
    print_solution(analysis, solution, args.band.zeta);

    if let Some(path) = &args.json {
        timings.time("json", || solution_json(Path::new(path), analysis, solution, args.band.zeta))?;
        say!("wrote {path}");
    }
    if let Some(path) = &args.csv {
        solution_csv(Path::new(path), solution, args.band.zeta)?;
        say!("wrote {path}");
    }
    if let Some(dir) = &args.export_matrices {
        let dir = Path::new(dir);
        timings.time("export matrices", || {
            export_matrices(&analysis.model, Some(&solution.statics), dir)?;
            export_reduced_system(analysis, solution, dir)
        })?;
        say!("wrote K, M, C, the projected and the reduced M_r, C_r, K_r and their description into {}", dir.display());
    }
    if args.timings {
        say!("\ntimings:");
        for (stage, d) in timings.stages() {
            say!("  {:<20} {:>9.3} s", stage, d.as_secs_f64());
        }
        say!("  {:<20} {:>9.3} s", "total", timings.total().as_secs_f64());
    }
    Ok(())
}

fn print_solution(analysis: &Analysis, solution: &ComplexSolution, zeta: f64) {
    let p = &solution.parameters;
    let unstable = solution.eigenvalues.iter().filter(|e| e.damping_ratio < zeta).count();
    say!(
        "\ncomplex eigenvalues, mu = {:.4}, slope d(mu)/dV = {:.4} s/m, projected on {} normal modes (cutoff {} Hz), by {}{}: {} in {}-{} Hz, {unstable} unstable (zeta < {zeta})",
        p.mu,
        p.slope,
        solution.projected_on,
        analysis.model.scenario.analysis.cutoff_hz,
        solution.method,
        match solution.inverse_iterations {
            0 => String::new(),
            n => format!(" ({n} of its vectors by inverse iteration)"),
        },
        solution.eigenvalues.len(),
        solution.band.low(),
        solution.band.high(),
    );
    say!("{:>11} {:>11} {:>14} {:>9}", "f [Hz]", "zeta", "wavelength [m]", "");
    for e in &solution.eigenvalues {
        let flag = if e.damping_ratio < zeta { "UNSTABLE" } else { "" };
        say!("{:>11.3} {:>11.5} {:>14.5} {:>9}", e.frequency_hz, e.damping_ratio, e.wavelength, flag);
    }
    say!("{}", solution.outside.summary(solution.band));
    if solution.modes.is_empty() {
        return;
    }
    say!("\nmode shapes (kinetic energy shares; |dN| for the shape scaled to a largest displacement of 1 m):");
    say!(
        "{:>11} {:>11} {:>14} {:>10} {:>10} {:>10} {:>12} {:>12}",
        "f [Hz]",
        "zeta",
        "wavelength [m]",
        "high rail",
        "low rail",
        "wheelset",
        "|dN_L| [N]",
        "|dN_R| [N]"
    );
    for m in &solution.modes {
        let e = &m.eigenvalue;
        say!(
            "{:>11.3} {:>11.5} {:>14.5} {:>9.1}% {:>9.1}% {:>9.1}% {:>12.4e} {:>12.4e}",
            e.frequency_hz,
            e.damping_ratio,
            e.wavelength,
            100.0 * m.location.high_rail,
            100.0 * m.location.low_rail,
            100.0 * m.location.wheelset,
            m.normal_force[0].norm(),
            m.normal_force[1].norm()
        );
    }
}
