//! `railmodes export`: PNG frames (and a GIF) of one cycle of a complex mode,
//! rendered off-screen, from a scenario solved here or from a `solve --json`
//! file.

use std::path::Path;

use clap::Args;
use faer::c64;

use super::band_for;
use crate::output::check_writable;
use crate::render::caption::caption_panel;
use crate::render::frame::{suggested_samples, OFFSCREEN_FORMAT};
use crate::render::{write_frames, FrameSettings, Gpu, ModeScene, Renderer, View, ViewPreset};
use crate::solver::analysis::{Analysis, Shapes};
use crate::solver::model::Model;
use crate::solver::scenario::Scenario;
use crate::solver::stability::SolveParameters;
use crate::solver::timings::Timings;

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

fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let bad = || format!("--size expects WIDTHxHEIGHT in pixels (e.g. 1280x720), got `{text}`");
    let (w, h) = text.split_once('x').ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(bad());
    }
    Ok((w, h))
}

/// A mode to draw: its shape on the model's DOFs and its caption values.
struct Chosen {
    model: Model,
    shape: Vec<c64>,
    mu: f64,
    frequency_hz: f64,
    damping_ratio: f64,
    wavelength: f64,
    growth_per_radian: f64,
}

pub fn run(args: &ExportArgs) -> Result<(), String> {
    let (width, height) = parse_size(&args.size)?;
    let view = ViewPreset::from_name(&args.view).ok_or_else(|| {
        let names: Vec<&str> = ViewPreset::ALL.iter().map(|v| v.name()).collect();
        format!("--view `{}` is unknown; views: {}", args.view, names.join(", "))
    })?;
    if !(args.scale.is_finite() && args.scale > 0.0) {
        return Err(format!("--scale must be a positive number, got {}", args.scale));
    }
    if args.mode.is_none() && !args.most_unstable {
        return Err("choose the mode to draw: --mode K or --most-unstable".into());
    }
    if args.mode == Some(0) {
        return Err("--mode counts from 1".into());
    }
    // Output and GPU first: a bad path or no adapter is a one-line error
    // before any solve.
    let out = Path::new(&args.out);
    if out.read_dir().is_ok_and(|mut entries| entries.next().is_some()) {
        return Err(format!("--out {}: the directory is not empty (frames go into a new or empty one)", args.out));
    }
    for path in [Some(out), args.gif.as_deref().map(Path::new)].into_iter().flatten() {
        if !path.exists() {
            check_writable(path).map_err(|e| e.to_string())?;
        }
    }

    let gpu = Gpu::headless().map_err(|e| e.to_string())?;
    let samples = args.msaa.unwrap_or_else(|| suggested_samples(&gpu));
    let mut renderer = Renderer::new(gpu, OFFSCREEN_FORMAT, samples).map_err(|e| format!("--msaa {samples}: {e}"))?;
    let chosen = match (&args.scenario, &args.json) {
        (Some(path), None) => solve_mode(path, args)?,
        (None, Some(path)) => mode_from_json(path, args)?,
        _ => return Err("give a scenario to solve (--scenario FILE) or a solution (--json FILE)".into()),
    };
    let mut scene = ModeScene::new(&chosen.model);
    scene.set_mode(&chosen.shape).map_err(|e| e.to_string())?;
    let caption = if args.no_caption {
        None
    } else {
        let lines = [
            format!("{} · μ = {:.3}", chosen.model.scenario.name, chosen.mu),
            format!(
                "f = {:.2} Hz · ζ = {:.4} · wavelength {:.1} mm",
                chosen.frequency_hz,
                chosen.damping_ratio,
                1e3 * chosen.wavelength
            ),
        ];
        let px = (height as f32 / 32.0).max(12.0);
        Some(std::sync::Arc::new(caption_panel(&lines, px).map_err(|e| e.to_string())?))
    };
    let settings = FrameSettings {
        overlay: caption,
        scale_factor: args.scale,
        growth_per_radian: chosen.growth_per_radian,
        view: View::Preset(view),
        width,
        height,
        show_sleepers: !args.no_sleepers,
        show_springs: args.springs,
        ..Default::default()
    };
    let report = write_frames(&mut renderer, &scene, &settings, args.frames, out, args.gif.as_deref().map(Path::new))
        .map_err(|e| e.to_string())?;
    let stages = &report.stages;
    say!(
        "mode {:.3} Hz, zeta {:.5}: wrote {} frames ({}x{}, {}x MSAA, view {}) into {}, {:.1} ms per frame \
         (wall time / frames; stages, overlapping: render + readback {:.1} ms, PNG encode {:.1} ms, write {:.1} ms)",
        chosen.frequency_hz,
        chosen.damping_ratio,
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

fn solve_mode(path: &str, args: &ExportArgs) -> Result<Chosen, String> {
    let scenario = Scenario::load(path, &args.overrides).map_err(|e| e.to_string())?;
    let band = band_for(&args.band, &scenario)?;
    let analysis = Analysis::run(&scenario, &mut Timings::default()).map_err(|e| e.to_string())?;
    let parameters = SolveParameters::from_scenario(&scenario);
    let solution =
        analysis.solve(&parameters, band, Shapes::None, &mut Timings::default()).map_err(|e| e.to_string())?;
    let eigenvalue = match args.mode {
        Some(k) => {
            let mut by_frequency = solution.eigenvalues.clone();
            by_frequency.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
            *by_frequency
                .get(k - 1)
                .ok_or_else(|| format!("--mode {k}: only {} modes in the band", by_frequency.len()))?
        }
        None => *solution.eigenvalues.first().ok_or("no mode in the band")?,
    };
    let pencil = analysis.stability.pencil(&parameters).map_err(|e| e.to_string())?;
    let mode = analysis
        .stability
        .mode(&analysis.model, &analysis.tied, &parameters, &pencil, &eigenvalue)
        .map_err(|e| e.to_string())?;
    Ok(Chosen {
        shape: mode.shape,
        mu: parameters.mu,
        frequency_hz: eigenvalue.frequency_hz,
        damping_ratio: eigenvalue.damping_ratio,
        wavelength: eigenvalue.wavelength,
        growth_per_radian: eigenvalue.real / eigenvalue.imag,
        model: analysis.model,
    })
}

fn mode_from_json(path: &str, args: &ExportArgs) -> Result<Chosen, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {path}: {e}"))?;
    let file: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{path}: not JSON: {e}"))?;
    if file["format"] != crate::export::solution::SOLUTION_FORMAT {
        return Err(format!("{path}: not a `railmodes solve --json` file (format {})", file["format"]));
    }
    let scenario: Scenario =
        serde_json::from_value(file["scenario"].clone()).map_err(|e| format!("{path}: scenario: {e}"))?;
    let modes = file["modes"].as_array().filter(|m| !m.is_empty()).ok_or(format!("{path}: holds no mode shapes"))?;
    let mode = match args.mode {
        Some(k) => modes.get(k - 1).ok_or_else(|| format!("--mode {k}: {path} holds {} mode shapes", modes.len()))?,
        None => modes
            .iter()
            .min_by(|a, b| {
                a["damping_ratio"].as_f64().unwrap_or(0.0).total_cmp(&b["damping_ratio"].as_f64().unwrap_or(0.0))
            })
            .expect("non-empty"),
    };
    let numbers = |key: &str| -> Result<Vec<f64>, String> {
        mode[key]
            .as_array()
            .ok_or(format!("{path}: mode without {key}"))?
            .iter()
            .map(|v| v.as_f64().ok_or(format!("{path}: {key} holds a non-number")))
            .collect()
    };
    let (re, im) = (numbers("shape_re")?, numbers("shape_im")?);
    let model = Model::build(&scenario).map_err(|e| e.to_string())?;
    if re.len() != model.ndof || im.len() != model.ndof {
        return Err(format!("{path}: shapes have {} values, the scenario's model has {} DOFs", re.len(), model.ndof));
    }
    let value = |key: &str| mode[key].as_f64().unwrap_or(f64::NAN);
    Ok(Chosen {
        shape: re.iter().zip(&im).map(|(&a, &b)| c64::new(a, b)).collect(),
        mu: file["parameters"]["mu"].as_f64().unwrap_or(f64::NAN),
        frequency_hz: value("frequency_hz"),
        damping_ratio: value("damping_ratio"),
        wavelength: value("wavelength"),
        growth_per_radian: value("real") / value("imag"),
        model,
    })
}
