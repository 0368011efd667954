//! `railmodes export`: PNG frames (and a GIF) of one cycle of a complex mode,
//! rendered off-screen, from a scenario solved here or from a `solve --json`
//! file.

use std::path::Path;

use clap::Args;
use faer::c64;

use super::CliError;
use crate::export::frames::write_frames;
use crate::export::solution::read_solution;
use crate::output::{check_dir_creatable, check_writable};
use crate::render::caption::{caption_panel, mode_caption};
use crate::render::frame::{suggested_samples, OFFSCREEN_FORMAT};
use crate::render::surface::SceneGeometry;
use crate::render::{ColourBy, FrameSettings, Gpu, ModeScene, Renderer, View, ViewPreset};
use crate::solver::analysis::band::Band;
use crate::solver::analysis::cache::AnalysisCache;
use crate::solver::analysis::stability::ComplexEigenvalue;
use crate::solver::analysis::timings::Timings;
use crate::solver::analysis::{AnalysisError, Shapes};
use crate::solver::model::Model;
use crate::solver::scenario::Scenario;

#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Scenario file (TOML) to solve; or give --json.
    #[arg(long, conflicts_with = "json")]
    pub scenario: Option<String>,
    /// Override a scenario value by its dotted key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "scenario")]
    pub overrides: Vec<String>,
    /// A solution written by `railmodes solve --json` (its mode shapes are drawn).
    #[arg(long, value_name = "FILE")]
    pub json: Option<String>,
    /// The K-th mode: by rising frequency in the band when solving, or the
    /// K-th mode with a shape in the JSON file (1-based).
    #[arg(long, conflicts_with = "most_unstable")]
    pub mode: Option<usize>,
    /// The mode with the most negative damping ratio.
    #[arg(long)]
    pub most_unstable: bool,
    /// Frequency band, Hz, as MIN:MAX (when solving).
    #[arg(long, default_value = "20:1200")]
    pub band: String,
    /// Frames over one cycle.
    #[arg(long, default_value_t = 24)]
    pub frames: usize,
    /// Image size as WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720")]
    pub size: String,
    /// Camera: contact-left, contact-right, wheelset, side, end, track.
    #[arg(long, default_value = "wheelset")]
    pub view: String,
    /// Times the automatic amplitude (largest displacement 5 % of the wheel radius).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    /// Output directory for the PNG frames (new or empty).
    #[arg(long)]
    pub out: String,
    /// Also write an animated GIF of the cycle.
    #[arg(long, value_name = "FILE")]
    pub gif: Option<String>,
    /// Leave out the caption (scenario, μ, f, ζ, wavelength).
    #[arg(long)]
    pub no_caption: bool,
    /// Draw the sleeper supports' springs (coils moving with the rails).
    #[arg(long)]
    pub springs: bool,
    /// Leave out the sleeper blocks.
    #[arg(long)]
    pub no_sleepers: bool,
    /// Samples per pixel, 1 or 4 (anti-aliasing). Default: 4 on a GPU, 1 on
    /// a software rasteriser (lavapipe), where 4× costs about twice the frame time.
    #[arg(long, value_name = "N")]
    pub msaa: Option<u32>,
}

fn parse_size(text: &str) -> Result<(u32, u32), CliError> {
    let bad = || CliError::argument("--size", format!("expects WIDTHxHEIGHT in pixels (e.g. 1280x720), got `{text}`"));
    let (w, h) = text.split_once('x').ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(bad());
    }
    Ok((w, h))
}

/// A mode to draw: its shape on the model's DOFs and its caption values.
struct Chosen {
    /// The model's drawable surface and its scenario's name.
    geometry: SceneGeometry,
    name: String,
    shape: Vec<c64>,
    mu: f64,
    eigenvalue: ComplexEigenvalue,
}

pub fn run(args: &ExportArgs) -> Result<(), CliError> {
    let (width, height) = parse_size(&args.size)?;
    let view = ViewPreset::from_name(&args.view).ok_or_else(|| {
        let names: Vec<&str> = ViewPreset::ALL.iter().map(|v| v.name()).collect();
        CliError::argument("--view", format!("`{}` is unknown; views: {}", args.view, names.join(", ")))
    })?;
    if !(args.scale.is_finite() && args.scale > 0.0) {
        return Err(CliError::argument("--scale", format!("must be a positive number, got {}", args.scale)));
    }
    if args.mode.is_none() && !args.most_unstable {
        return Err(CliError::Usage("choose the mode to draw: --mode K or --most-unstable".into()));
    }
    if args.frames == 0 {
        return Err(CliError::argument("--frames", "must be at least 1"));
    }
    if args.mode == Some(0) {
        return Err(CliError::argument("--mode", "counts from 1"));
    }
    // Output and GPU first: a bad path or no adapter is a one-line error
    // before any solve.
    let out = Path::new(&args.out);
    if out.read_dir().is_ok_and(|mut entries| entries.next().is_some()) {
        return Err(CliError::argument(
            "--out",
            format!("{}: the directory is not empty (frames go into a new or empty one)", args.out),
        ));
    }
    check_dir_creatable(out)?;
    if let Some(gif) = &args.gif {
        check_writable(Path::new(gif))?;
    }

    let gpu = Gpu::headless()?;
    let samples = args.msaa.unwrap_or_else(|| suggested_samples(&gpu));
    let mut renderer = Renderer::new(gpu, OFFSCREEN_FORMAT, samples)
        .map_err(|e| CliError::argument("--msaa", format!("{samples}: {e}")))?;
    let chosen = match (&args.scenario, &args.json) {
        (Some(path), None) => solve_mode(path, args)?,
        (None, Some(path)) => mode_from_json(path, args)?,
        _ => {
            return Err(CliError::Usage(
                "give a scenario to solve (--scenario FILE) or a solution (--json FILE)".into(),
            ))
        }
    };
    let mut scene = ModeScene::new(chosen.geometry);
    scene.set_mode(&chosen.shape)?;
    let colour = ColourBy::Displacement;
    let caption = if args.no_caption {
        None
    } else {
        let [what, mode] = mode_caption(&chosen.name, chosen.mu, &chosen.eigenvalue);
        let lines = [
            what,
            mode,
            format!("colour bar (right): {}, 0 at its foot, 1 at its top", colour.legend().unwrap_or_default()),
        ];
        let px = (height as f32 / 32.0).max(12.0);
        Some(std::sync::Arc::new(caption_panel(&lines, px)?))
    };
    let settings = FrameSettings {
        overlay: caption,
        scale_factor: args.scale,
        growth_per_radian: chosen.eigenvalue.real / chosen.eigenvalue.imag,
        view: View::Preset(view),
        width,
        height,
        show_sleepers: !args.no_sleepers,
        show_springs: args.springs,
        colour,
        ..Default::default()
    };
    let report = write_frames(&mut renderer, &scene, &settings, args.frames, out, args.gif.as_deref().map(Path::new))?;
    let stages = &report.stages;
    say!(
        "mode {:.3} Hz, zeta {:.5}: wrote {} frames ({}x{}, {}x MSAA, view {}) into {}, {:.1} ms per frame \
         (wall time / frames; stages, overlapping: render + readback {:.1} ms, PNG encode {:.1} ms, write {:.1} ms)",
        chosen.eigenvalue.frequency_hz,
        chosen.eigenvalue.damping_ratio,
        report.files.len(),
        width,
        height,
        samples,
        view.name(),
        args.out,
        1e3 * report.per_frame_seconds,
        1e3 * stages.render,
        1e3 * stages.png_encode,
        1e3 * stages.write
    );
    if let Some(gif) = &report.gif {
        say!("wrote {} ({:.2} s)", gif.display(), report.gif_seconds);
    }
    Ok(())
}

/// The mode solved here: its shape from its modal vector, as the viewer
/// expands it.
fn solve_mode(path: &str, args: &ExportArgs) -> Result<Chosen, CliError> {
    let scenario = Scenario::load(path, &args.overrides)?;
    let band = Band::parse(&args.band)?.within_cutoff(scenario.analysis.cutoff_hz)?;
    let solved = AnalysisCache::new(1).solve(&scenario, band, Shapes::None, &mut Timings::default())?;
    let solution = &solved.solution;
    let index = match args.mode {
        Some(k) => {
            let mut by_frequency: Vec<usize> = (0..solution.eigenvalues.len()).collect();
            by_frequency.sort_by(|&a, &b| {
                solution.eigenvalues[a].frequency_hz.total_cmp(&solution.eigenvalues[b].frequency_hz)
            });
            *by_frequency.get(k - 1).ok_or_else(|| {
                CliError::argument("--mode", format!("{k}: only {} modes in the band", by_frequency.len()))
            })?
        }
        None if solution.eigenvalues.is_empty() => return Err(CliError::Usage(format!("no mode in {band}"))),
        None => 0,
    };
    let a = &solved.analysis;
    let (eigenvalue, parameters) = (solution.eigenvalues[index], solution.parameters);
    let mode = a
        .stability
        .expand(&a.model, &a.tied, &parameters, &eigenvalue, &solution.modal[index])
        .map_err(AnalysisError::from)?;
    Ok(Chosen {
        geometry: SceneGeometry::new(&a.model),
        name: scenario.name.clone(),
        shape: mode.shape,
        mu: parameters.mu,
        eigenvalue,
    })
}

/// A mode of a `solve --json` file, on the model rebuilt from its scenario.
fn mode_from_json(path: &str, args: &ExportArgs) -> Result<Chosen, CliError> {
    let file = read_solution(Path::new(path))?;
    if file.modes.is_empty() {
        return Err(CliError::Usage(format!("{path} holds no mode shapes (solve --shapes unstable|all writes them)")));
    }
    let mode = match args.mode {
        Some(k) => file.modes.get(k - 1).ok_or_else(|| {
            CliError::argument("--mode", format!("{k}: {path} holds {} mode shapes", file.modes.len()))
        })?,
        None => file
            .modes
            .iter()
            .min_by(|a, b| a.eigenvalue.damping_ratio.total_cmp(&b.eigenvalue.damping_ratio))
            .expect("non-empty"),
    };
    let model = Model::build(&file.scenario)?;
    if mode.shape_re.len() != model.ndof {
        return Err(CliError::Usage(format!(
            "{path}: shapes have {} values, the scenario's model has {} DOFs",
            mode.shape_re.len(),
            model.ndof
        )));
    }
    Ok(Chosen {
        shape: mode.shape_re.iter().zip(&mode.shape_im).map(|(&a, &b)| c64::new(a, b)).collect(),
        mu: file.parameters.mu,
        eigenvalue: mode.eigenvalue,
        geometry: SceneGeometry::new(&model),
        name: file.scenario.name.clone(),
    })
}
