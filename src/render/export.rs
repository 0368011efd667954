//! Animation export: one cycle of a mode as a numbered PNG sequence, and
//! optionally a looping GIF.
//!
//! Everything is written beside its destination under a temporary name and
//! renamed into place at the end, so a failed or interrupted export leaves
//! neither a half-filled frame directory nor a truncated GIF.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::Instant;

use image::codecs::gif::{GifEncoder, Repeat};

use crate::output::OutputError;

use super::gpu::RenderError;
use super::renderer::{FrameSettings, Renderer};
use super::scene::ModeScene;

/// GIF frame time, ms (25 frames per second).
const GIF_FRAME_DELAY_MS: u32 = 40;
/// GIF colour quantisation speed, 1 (best) to 30 (fastest); 10 keeps the
/// colour map's gradients smooth at a few tens of ms a frame.
const GIF_SPEED: i32 = 10;

/// What an export wrote and how fast.
#[derive(Clone, Debug)]
pub struct ExportReport {
    /// The PNG frames, in phase order (frame k at θ₀ + 2πk/frames).
    pub files: Vec<PathBuf>,
    pub gif: Option<PathBuf>,
    /// Mean time per frame to render, read back, encode and write its PNG, s.
    pub per_frame_seconds: f64,
    /// Time spent encoding the GIF, s (0 without one).
    pub gif_seconds: f64,
}

/// Renders `frames` phases of one cycle, θ = θ₀ + 2πk/frames from the
/// settings' θ₀, into `out_dir/frame_0000.png`, … and, if asked, a looping
/// GIF of the same frames. `out_dir` must not exist or be empty.
pub fn write_frames(
    renderer: &mut Renderer,
    scene: &ModeScene,
    settings: &FrameSettings,
    frames: usize,
    out_dir: &Path,
    gif: Option<&Path>,
) -> Result<ExportReport, RenderError> {
    if frames == 0 {
        return Err(RenderError::Settings("an animation needs at least one frame".into()));
    }
    check_destination(out_dir)?;
    let staging = Staging::new(out_dir, gif)?;
    let mut gif_encoder = match &staging.gif {
        Some(path) => {
            let file = File::create(path).map_err(|e| output_error(path, e))?;
            let mut encoder = GifEncoder::new_with_speed(BufWriter::new(file), GIF_SPEED);
            encoder.set_repeat(Repeat::Infinite).map_err(|e| RenderError::Image(e.to_string()))?;
            Some(encoder)
        }
        None => None,
    };
    let (mut frame_seconds, mut gif_seconds) = (0.0, 0.0);
    let mut names = Vec::with_capacity(frames);
    for k in 0..frames {
        let started = Instant::now();
        let frame_settings = FrameSettings {
            theta: settings.theta + std::f64::consts::TAU * k as f64 / frames as f64,
            ..settings.clone()
        };
        let image = renderer.render(scene, &frame_settings)?;
        let name = format!("frame_{k:04}.png");
        let path = staging.dir.join(&name);
        let mut writer = BufWriter::new(File::create(&path).map_err(|e| output_error(&path, e))?);
        image.write_to(&mut writer, image::ImageFormat::Png).map_err(|e| RenderError::Image(e.to_string()))?;
        writer.into_inner().map_err(|e| output_error(&path, e.error()))?;
        frame_seconds += started.elapsed().as_secs_f64();
        names.push(name);
        if let Some(encoder) = &mut gif_encoder {
            let started = Instant::now();
            let delay = image::Delay::from_numer_denom_ms(GIF_FRAME_DELAY_MS, 1);
            encoder
                .encode_frame(image::Frame::from_parts(image, 0, 0, delay))
                .map_err(|e| RenderError::Image(e.to_string()))?;
            gif_seconds += started.elapsed().as_secs_f64();
        }
    }
    drop(gif_encoder);
    staging.commit(out_dir, gif)?;
    Ok(ExportReport {
        files: names.iter().map(|n| out_dir.join(n)).collect(),
        gif: gif.map(Path::to_path_buf),
        per_frame_seconds: frame_seconds / frames as f64,
        gif_seconds,
    })
}

/// The frame directory may be new, or an existing empty directory: an
/// export never mixes its frames with other files, nor deletes them.
fn check_destination(out_dir: &Path) -> Result<(), OutputError> {
    match std::fs::read_dir(out_dir) {
        Ok(mut entries) => match entries.next() {
            Some(_) => Err(output_error(out_dir, "directory exists and is not empty")),
            None => Ok(()),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(output_error(out_dir, e)),
    }
}

/// Temporary frame directory and GIF beside their destinations; removed
/// on drop unless committed.
struct Staging {
    dir: PathBuf,
    gif: Option<PathBuf>,
    committed: bool,
}

impl Staging {
    fn new(out_dir: &Path, gif: Option<&Path>) -> Result<Staging, OutputError> {
        let dir = temporary_beside(out_dir)?;
        let gif = gif.map(temporary_beside).transpose()?;
        // A leftover of a killed export with the same process id goes first.
        let _ = std::fs::remove_dir_all(&dir);
        // Not create_dir_all: a missing parent is the caller's error.
        std::fs::create_dir(&dir).map_err(|e| output_error(&dir, e))?;
        Ok(Staging { dir, gif, committed: false })
    }

    /// Renames the frame directory and then the GIF into place.
    fn commit(mut self, out_dir: &Path, gif: Option<&Path>) -> Result<(), OutputError> {
        if out_dir.is_dir() {
            // Checked empty before the export; remove_dir fails if that changed.
            std::fs::remove_dir(out_dir).map_err(|e| output_error(out_dir, e))?;
        }
        std::fs::rename(&self.dir, out_dir).map_err(|e| output_error(out_dir, e))?;
        if let (Some(staged), Some(target)) = (&self.gif, gif) {
            File::open(staged).and_then(|f| f.sync_all()).map_err(|e| output_error(target, e))?;
            std::fs::rename(staged, target).map_err(|e| output_error(target, e))?;
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.dir);
            if let Some(gif) = &self.gif {
                let _ = std::fs::remove_file(gif);
            }
        }
    }
}

/// `dir/.name.tmpPID` for `dir/name`.
fn temporary_beside(path: &Path) -> Result<PathBuf, OutputError> {
    let name = path.file_name().ok_or_else(|| output_error(path, "not a file or directory name"))?;
    Ok(path.with_file_name(format!(".{}.tmp{}", name.to_string_lossy(), std::process::id())))
}

fn output_error(path: &Path, cause: impl std::fmt::Display) -> OutputError {
    OutputError { path: path.display().to_string(), cause: cause.to_string() }
}
