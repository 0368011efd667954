//! The viewer driving itself for a benchmark: once the first mode is shown
//! it changes μ, waits for the re-solve, draws a number of frames, saves a
//! screenshot and closes, printing frame rate and re-solve latency.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use eframe::egui;

use super::median;
use super::session::{Session, SessionAction};
use super::view3d::ModeView;

/// What a benchmark run asks for: `frames` frames after the re-solve, then a
/// screenshot saved at `screenshot`.
#[derive(Clone, Debug)]
pub struct Benchmark {
    pub screenshot: PathBuf,
    pub frames: usize,
}

/// The automation steps of a benchmark run.
enum BenchmarkStep {
    WaitFirst,
    WaitResolve { asked: Instant, id: u64 },
    Frames { left: usize, latency: Duration, times: Vec<f64> },
    Screenshot { latency: Duration, times: Vec<f64> },
}

/// A benchmark in progress: its step, and the slot egui's screenshot
/// callback fills.
pub struct BenchmarkRun {
    benchmark: Benchmark,
    step: BenchmarkStep,
    screenshot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
}

impl BenchmarkRun {
    pub fn new(benchmark: Benchmark) -> BenchmarkRun {
        BenchmarkRun { benchmark, step: BenchmarkStep::WaitFirst, screenshot: Arc::new(Mutex::new(None)) }
    }

    /// Takes the next step, at the end of a frame that took `frame_time`
    /// seconds (`None` for the first frame).
    pub fn step(
        &mut self,
        ctx: &egui::Context,
        session: &mut Session,
        view: Option<&ModeView>,
        frame_time: Option<f64>,
    ) {
        let step = std::mem::replace(&mut self.step, BenchmarkStep::WaitFirst);
        self.step = match step {
            BenchmarkStep::WaitFirst if session.shape.is_some() => {
                session.apply(SessionAction::Mu((session.edit.friction.mu + 0.05).min(2.0)));
                session.apply(SessionAction::Resolve);
                BenchmarkStep::WaitResolve { asked: Instant::now(), id: session.solves.latest_id() }
            }
            BenchmarkStep::WaitResolve { asked, id } if session.solution.id >= id => {
                BenchmarkStep::Frames { left: self.benchmark.frames, latency: asked.elapsed(), times: Vec::new() }
            }
            BenchmarkStep::Frames { left: 0, latency, times } => {
                let slot = Arc::clone(&self.screenshot);
                ctx.request_screenshot(move |image| *slot.lock().expect("screenshot slot") = Some(image));
                BenchmarkStep::Screenshot { latency, times }
            }
            BenchmarkStep::Frames { left, latency, mut times } => {
                times.extend(frame_time);
                BenchmarkStep::Frames { left: left - 1, latency, times }
            }
            BenchmarkStep::Screenshot { latency, times } => {
                let image = self.screenshot.lock().expect("screenshot slot").take();
                if let Some(image) = image {
                    let path = &self.benchmark.screenshot;
                    let result = save_color_image(&image, path);
                    let fps = median(&times).map_or(f64::NAN, |t| 1.0 / t);
                    println!(
                        "viewer benchmark: {} frames, median {:.1} fps at {}x{} ({}); μ change to updated table {} ms; screenshot {}",
                        times.len(),
                        fps,
                        image.size[0],
                        image.size[1],
                        view.map_or("no view".into(), |v| v.adapter()),
                        latency.as_millis(),
                        match result {
                            Ok(()) => path.display().to_string(),
                            Err(e) => format!("failed: {e}"),
                        }
                    );
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
                BenchmarkStep::Screenshot { latency, times }
            }
            other => other,
        };
    }
}

fn save_color_image(image: &egui::ColorImage, path: &Path) -> Result<(), String> {
    let [w, h] = image.size;
    let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    let buffer = image::RgbaImage::from_raw(w as u32, h as u32, rgba).ok_or("screenshot has the wrong size")?;
    crate::output::write_atomic(path, |w| buffer.write_to(w, image::ImageFormat::Png).map_err(std::io::Error::other))
        .map_err(|e| e.to_string())
}
