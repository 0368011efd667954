//! Animation export: one cycle of a mode as a numbered PNG sequence, and
//! optionally a looping GIF.
//!
//! Frames are pipelined: the calling thread renders and reads back frame
//! k + 1 while a writer thread encodes and writes frame k, with at most
//! [`FRAMES_IN_FLIGHT`] frames waiting between them, so the CPU-bound PNG
//! (and GIF) encoding overlaps the rendering instead of adding to it. The
//! writer takes frames in order, so files are written in phase order.
//!
//! Everything is written beside its destination under a temporary name and
//! renamed into place at the end, so a failed or interrupted export leaves
//! neither a half-filled frame directory nor a truncated GIF.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Instant;

use image::codecs::gif::{GifEncoder, Repeat};
use image::codecs::png::{CompressionType, FilterType, PngEncoder};
use image::{ImageEncoder, RgbaImage};

use crate::output::{OutputError, StagedDir, StagedFile};
use crate::render::{FrameSettings, ModeScene, RenderError, Renderer};

/// Why an animation could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum FramesError {
    #[error("{0}")]
    Render(#[from] RenderError),
    #[error("{0}")]
    Output(#[from] OutputError),
    #[error("image encoding: {0}")]
    Image(String),
    #[error("an animation needs at least one frame")]
    NoFrames,
}

/// GIF frame time, ms (25 frames per second).
const GIF_FRAME_DELAY_MS: u32 = 40;
/// GIF colour quantisation speed, 1 (best) to 30 (fastest); 10 keeps the
/// colour map's gradients smooth at a few tens of ms a frame.
const GIF_SPEED: i32 = 10;
/// Rendered frames that may wait for the writer: one keeps both threads
/// busy; more would only hold more 1280×720 images in memory.
pub const FRAMES_IN_FLIGHT: usize = 1;
/// PNG settings: fast deflate (fdeflate) with the Paeth row filter. On
/// 1280×720 frames (release build) that encodes in about 4 ms and 490 kB,
/// against 8 ms and 500 kB with the adaptive filter and 110 ms and 370 kB
/// with the default (zlib-level) compression.
const PNG_COMPRESSION: CompressionType = CompressionType::Fast;
const PNG_FILTER: FilterType = FilterType::Paeth;

/// What an export wrote and how fast.
#[derive(Clone, Debug)]
pub struct ExportReport {
    /// The PNG frames, in phase order (frame k at θ₀ + 2πk/frames).
    pub files: Vec<PathBuf>,
    pub gif: Option<PathBuf>,
    /// Wall time of the whole export divided by the frames, s: render,
    /// readback, PNG encoding and writing (and the GIF when asked for),
    /// as pipelined.
    pub per_frame_seconds: f64,
    /// Time spent encoding the GIF, s (0 without one); it overlaps rendering.
    pub gif_seconds: f64,
    /// Mean time per frame in each stage, s; the stages overlap.
    pub stages: StageSeconds,
}

/// Mean time per frame of each export stage, s. Render and readback run
/// on the calling thread, encoding and writing on the writer thread, at
/// the same time: their sum exceeds the wall time per frame.
#[derive(Clone, Copy, Debug, Default)]
pub struct StageSeconds {
    /// Recording, submitting and drawing the frame, reading it back.
    pub render: f64,
    /// PNG encoding into memory.
    pub png_encode: f64,
    /// Writing the PNG file.
    pub write: f64,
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
) -> Result<ExportReport, FramesError> {
    if frames == 0 {
        return Err(FramesError::NoFrames);
    }
    check_destination(out_dir)?;
    let started = Instant::now();
    let staging = StagedDir::new(out_dir)?;
    let staged_gif = gif.map(StagedFile::new).transpose()?;
    let gif_encoder = match &staged_gif {
        Some(staged) => {
            let mut encoder = GifEncoder::new_with_speed(BufWriter::new(staged.create()?), GIF_SPEED);
            encoder.set_repeat(Repeat::Infinite).map_err(|e| FramesError::Image(e.to_string()))?;
            Some(encoder)
        }
        None => None,
    };
    let mut writer = FrameWriter {
        dir: staging.path().to_path_buf(),
        gif: gif_encoder,
        names: Vec::new(),
        totals: StageSeconds::default(),
        gif_seconds: 0.0,
    };
    let mut render_seconds = 0.0;
    let writer = std::thread::scope(|scope| {
        let (sender, receiver) = mpsc::sync_channel::<RgbaImage>(FRAMES_IN_FLIGHT);
        let writing = scope.spawn(move || {
            for image in receiver {
                writer.write(image)?;
            }
            Ok::<FrameWriter, FramesError>(writer)
        });
        let mut rendered = Ok(());
        for k in 0..frames {
            let frame_started = Instant::now();
            let frame_settings = FrameSettings {
                theta: settings.theta + std::f64::consts::TAU * k as f64 / frames as f64,
                ..settings.clone()
            };
            match renderer.render(scene, &frame_settings) {
                Ok(image) => {
                    render_seconds += frame_started.elapsed().as_secs_f64();
                    // A closed channel means the writer failed: its error is returned below.
                    if sender.send(image).is_err() {
                        break;
                    }
                }
                Err(e) => {
                    rendered = Err(FramesError::from(e));
                    break;
                }
            }
        }
        drop(sender);
        let written = writing.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        rendered.and(written)
    })?;
    let FrameWriter { gif: gif_encoder, names, totals, gif_seconds, .. } = writer;
    drop(gif_encoder);
    staging.commit()?;
    if let Some(staged) = staged_gif {
        staged.commit()?;
    }
    let mean = |total: f64| total / frames as f64;
    Ok(ExportReport {
        files: names.iter().map(|n| out_dir.join(n)).collect(),
        gif: gif.map(Path::to_path_buf),
        per_frame_seconds: mean(started.elapsed().as_secs_f64()),
        gif_seconds,
        stages: StageSeconds {
            render: mean(render_seconds),
            png_encode: mean(totals.png_encode),
            write: mean(totals.write),
        },
    })
}

/// The writer thread's end of an export: encodes each frame it is handed
/// as the next PNG of the staging directory and the next GIF frame.
struct FrameWriter {
    dir: PathBuf,
    gif: Option<GifEncoder<BufWriter<File>>>,
    names: Vec<String>,
    /// Seconds spent encoding and writing PNGs (summed over the frames)...
    totals: StageSeconds,
    /// ... and encoding the GIF.
    gif_seconds: f64,
}

impl FrameWriter {
    fn write(&mut self, image: RgbaImage) -> Result<(), FramesError> {
        let started = Instant::now();
        let mut png = Vec::new();
        PngEncoder::new_with_quality(&mut png, PNG_COMPRESSION, PNG_FILTER)
            .write_image(image.as_raw(), image.width(), image.height(), image::ExtendedColorType::Rgba8)
            .map_err(|e| FramesError::Image(e.to_string()))?;
        let encoded = Instant::now();
        let name = format!("frame_{:04}.png", self.names.len());
        let path = self.dir.join(&name);
        std::fs::write(&path, &png).map_err(|e| OutputError::new(&path, e))?;
        let written = Instant::now();
        self.names.push(name);
        self.totals.png_encode += (encoded - started).as_secs_f64();
        self.totals.write += (written - encoded).as_secs_f64();
        if let Some(encoder) = &mut self.gif {
            let delay = image::Delay::from_numer_denom_ms(GIF_FRAME_DELAY_MS, 1);
            encoder
                .encode_frame(image::Frame::from_parts(image, 0, 0, delay))
                .map_err(|e| FramesError::Image(e.to_string()))?;
            self.gif_seconds += written.elapsed().as_secs_f64();
        }
        Ok(())
    }
}

/// The frame directory may be new, or an existing empty directory: an
/// export never mixes its frames with other files, nor deletes them.
fn check_destination(out_dir: &Path) -> Result<(), OutputError> {
    match std::fs::read_dir(out_dir) {
        Ok(mut entries) => match entries.next() {
            Some(_) => Err(OutputError::new(out_dir, "directory exists and is not empty")),
            None => Ok(()),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(OutputError::new(out_dir, e)),
    }
}
