//! The viewer's window: parameters on the left, the animated mode in the
//! middle, the mode table on the right, the stability map and the μ sweep
//! below, the status bar at the bottom. Every solve runs on a solver thread;
//! the UI only submits requests and takes replies.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use eframe::{egui, egui_wgpu};
use egui_plot::{HLine, Legend, Plot, PlotPoints, Points, VLine};

use crate::render::{ColourBy, ViewPreset};
use crate::solver::analysis::band::Band;
use crate::solver::analysis::stability::{ComplexEigenvalue, ComplexMode, SolveParameters};
use crate::solver::model::EnergyShares;
use crate::solver::scenario::Scenario;

use super::file_dialog::{FileDialogs, Pick};
use super::live::{
    LiveSolution, ShapeBackend, ShapeRequest, SolveBackend, SolveRequest, SweepBackend, SweepPoint, SweepRequest,
};
use super::solver_thread::{LatestReply, SolverThread};
use super::view3d::{Display, ModeView, GROWTH_CYCLES};

/// What the viewer opens on, and what automation asks of it.
#[derive(Clone, Debug)]
pub struct ViewerOptions {
    pub scenario_path: String,
    pub overrides: Vec<String>,
    pub band: (f64, f64),
    pub zeta: f64,
    /// Start in presentation mode.
    pub presentation: bool,
    /// Start in the teaching preset (presentation mode with the
    /// two-degree-of-freedom model beside the full one).
    pub teaching: bool,
    /// Automation: once the first solution is shown, change μ by this much,
    /// wait for the re-solve, draw `frames` frames, save a screenshot here
    /// and close, printing frame rate and re-solve latency.
    pub benchmark: Option<Benchmark>,
}

#[derive(Clone, Debug)]
pub struct Benchmark {
    pub screenshot: PathBuf,
    pub frames: usize,
}

/// μ values of the background sweep.
fn sweep_mus() -> Vec<f64> {
    (0..=40).map(|k| k as f64 * 0.02).collect()
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SortKey {
    Damping,
    Frequency,
}

/// The automation steps of a benchmark run.
enum BenchmarkStep {
    WaitFirst,
    WaitResolve { asked: Instant, id: u64 },
    Frames { left: usize, latency: Duration, times: Vec<f64> },
    Screenshot { latency: Duration, times: Vec<f64> },
}

pub struct ViewerApp {
    options: ViewerOptions,
    /// The scenario as loaded (the reset target) and as edited.
    loaded: Scenario,
    edit: Scenario,
    band: (f64, f64),
    solves: SolverThread<SolveBackend>,
    shapes: SolverThread<ShapeBackend>,
    sweeps: SolverThread<SweepBackend>,
    solution: LatestReply<LiveSolution>,
    /// When each pending solve was asked for, to report latency.
    asked: Vec<(u64, Instant)>,
    latency: Option<Duration>,
    /// The shape shown: (solution id, eigenvalue), and the mode.
    shape_key: Option<(u64, ComplexEigenvalue)>,
    shape: Option<ComplexMode>,
    shape_error: Option<String>,
    sweep: Option<Vec<SweepPoint>>,
    /// What the sweep was asked for: structure, parameters but μ, band.
    sweep_key: Option<(usize, SolveParameters, Band)>,
    /// Index into the solution's eigenvalues (most unstable first).
    selected: Option<usize>,
    sort: SortKey,
    unstable_only: bool,
    display: Display,
    view: Option<ModeView>,
    view_error: Option<String>,
    presentation: bool,
    teaching: bool,
    note: Option<String>,
    export_dir: String,
    last_frame: Option<Instant>,
    frame_times: Vec<f64>,
    scenario_files: Vec<PathBuf>,
    open_path: String,
    dialogs: FileDialogs,
    benchmark: Option<BenchmarkStep>,
    screenshot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
}

impl ViewerApp {
    /// The viewer on `ctx` (woken by the solver threads), drawing its 3D view
    /// with the device of `render_state`.
    pub fn new(
        ctx: &egui::Context,
        render_state: Option<&egui_wgpu::RenderState>,
        options: ViewerOptions,
    ) -> Result<ViewerApp, String> {
        let loaded = Scenario::load(&options.scenario_path, &options.overrides).map_err(|e| e.to_string())?;
        let (view, view_error) = match render_state {
            Some(rs) => match ModeView::new(rs) {
                Ok(v) => (Some(v), None),
                Err(e) => (None, Some(e.to_string())),
            },
            None => (None, Some("the viewer needs the wgpu renderer".into())),
        };
        let solves = SolverThread::spawn(SolveBackend::default(), wake(ctx));
        let sweeps = SolverThread::spawn(SweepBackend { yield_to: solves.busy() }, wake(ctx));
        let mut app = ViewerApp {
            band: options.band,
            edit: loaded.clone(),
            loaded,
            solves,
            shapes: SolverThread::spawn(ShapeBackend, wake(ctx)),
            sweeps,
            solution: LatestReply::default(),
            asked: Vec::new(),
            latency: None,
            shape_key: None,
            shape: None,
            shape_error: None,
            sweep: None,
            sweep_key: None,
            selected: None,
            sort: SortKey::Damping,
            unstable_only: false,
            display: Display::default(),
            view,
            view_error,
            presentation: options.presentation || options.teaching,
            teaching: options.teaching,
            note: None,
            export_dir: "railmodes-export".into(),
            last_frame: None,
            frame_times: Vec::new(),
            scenario_files: scenario_files(Path::new("assets")),
            open_path: options.scenario_path.clone(),
            dialogs: FileDialogs::default(),
            benchmark: options.benchmark.as_ref().map(|_| BenchmarkStep::WaitFirst),
            screenshot: Arc::new(Mutex::new(None)),
            options,
        };
        if app.options.teaching {
            app.teaching_preset();
        }
        app.resolve();
        Ok(app)
    }

    /// The mode table as shown: eigenvalues in display order.
    pub fn table(&self) -> Vec<ComplexEigenvalue> {
        let rows = self.rows();
        self.current().map(|s| rows.iter().map(|&i| s.solution.eigenvalues[i]).collect()).unwrap_or_default()
    }

    /// μ of the solution shown.
    pub fn solved_mu(&self) -> Option<f64> {
        self.current().map(|s| s.parameters.mu)
    }

    /// The eigenvalue of the mode drawn.
    pub fn shown_mode(&self) -> Option<ComplexEigenvalue> {
        self.shape.as_ref().map(|m| m.eigenvalue)
    }

    /// The error the status bar shows, if any.
    pub fn status_error(&self) -> Option<String> {
        self.solution
            .error
            .as_ref()
            .map(|e| format!("solve failed: {e}"))
            .or_else(|| self.shape_error.as_ref().map(|e| format!("mode shape failed: {e}")))
            .or_else(|| self.view_error.clone())
            .or_else(|| self.view.as_ref().and_then(|v| v.error.clone()))
    }

    /// Whether a solve or a shape is still to come.
    pub fn busy(&self) -> bool {
        !self.asked.is_empty()
            || self.solves.progress().running.is_some()
            || self.shapes.progress().running.is_some()
            || self.shape_key.is_some_and(|(_, e)| {
                self.shape.as_ref().is_none_or(|m| m.eigenvalue != e) && self.shape_error.is_none()
            })
    }

    /// Asks for a solve of the edited scenario.
    fn resolve(&mut self) {
        let id = self.solves.submit(SolveRequest { scenario: self.edit.clone(), band: self.band });
        self.asked.push((id, Instant::now()));
    }

    /// The current good solution, if any.
    fn current(&self) -> Option<&LiveSolution> {
        self.solution.good.as_ref().map(|(_, s)| s)
    }

    /// Takes the replies of the three threads.
    fn take_replies(&mut self) {
        for reply in self.solves.poll() {
            let id = reply.id;
            let previous = self.selected_eigenvalue();
            if self.solution.accept(reply) {
                if let Some(pos) = self.asked.iter().position(|(i, _)| *i == id) {
                    self.latency = Some(self.asked[pos].1.elapsed());
                    self.asked.drain(..=pos);
                }
                if self.solution.good.as_ref().is_some_and(|(good, _)| *good == id) {
                    self.on_new_solution(previous);
                }
            }
        }
        for reply in self.shapes.poll() {
            if reply.id == self.shapes.latest_id() {
                match reply.outcome {
                    Ok(mode) => {
                        if let (Some(view), Some((_, sol))) = (&mut self.view, &self.solution.good) {
                            let growth = mode.eigenvalue.real / mode.eigenvalue.imag;
                            view.show(&sol.structure, Some((&mode.shape, growth)));
                        }
                        self.shape = Some(mode);
                        self.shape_error = None;
                    }
                    Err(e) => self.shape_error = Some(e),
                }
            }
        }
        for reply in self.sweeps.poll() {
            // Only the sweep of the newest solution counts; older ones stop early.
            if reply.id == self.sweeps.latest_id() {
                if let Ok(points) = reply.outcome {
                    self.sweep = Some(points);
                }
            }
        }
    }

    fn selected_eigenvalue(&self) -> Option<ComplexEigenvalue> {
        let sol = self.current()?;
        self.selected.and_then(|i| sol.solution.eigenvalues.get(i).copied())
    }

    /// Keeps the selection on the mode nearest in frequency to the one shown
    /// before (the most unstable mode at first), and starts the μ sweep.
    fn on_new_solution(&mut self, previous: Option<ComplexEigenvalue>) {
        let Some((_, sol)) = &self.solution.good else { return };
        let eigenvalues = &sol.solution.eigenvalues;
        let selected = match previous {
            Some(p) => eigenvalues
                .iter()
                .enumerate()
                .min_by(|a, b| {
                    (a.1.frequency_hz - p.frequency_hz).abs().total_cmp(&(b.1.frequency_hz - p.frequency_hz).abs())
                })
                .map(|(i, _)| i),
            None => (!eigenvalues.is_empty()).then_some(0),
        };
        // The sweep varies μ: a new μ alone keeps it, anything else redoes it.
        let key =
            (Arc::as_ptr(&sol.structure) as usize, SolveParameters { mu: 0.0, ..sol.parameters }, sol.solution.band);
        if self.sweep_key != Some(key) {
            self.sweep_key = Some(key);
            self.sweep = None;
            self.sweeps.submit(SweepRequest {
                structure: Arc::clone(&sol.structure),
                parameters: sol.parameters,
                band: sol.solution.band,
                mus: sweep_mus(),
            });
        }
        if let Some(view) = &mut self.view {
            if self.shape.is_none() || sol.rebuilt {
                view.show(&sol.structure, None);
            }
        }
        self.selected = selected;
        self.request_shape();
    }

    fn request_shape(&mut self) {
        let (Some(e), Some((id, sol))) = (self.selected_eigenvalue(), self.solution.good.as_ref()) else { return };
        if self.shape_key == Some((*id, e)) {
            return;
        }
        self.shape_key = Some((*id, e));
        self.shape_error = None;
        let Some(modal) = self.selected.and_then(|i| sol.solution.modal.get(i)) else { return };
        self.shapes.submit(ShapeRequest {
            structure: Arc::clone(&sol.structure),
            parameters: sol.parameters,
            eigenvalue: e,
            modal: modal.clone(),
        });
    }

    /// Rows of the table in display order: indices into the eigenvalues.
    fn rows(&self) -> Vec<usize> {
        let Some(sol) = self.current() else { return Vec::new() };
        let e = &sol.solution.eigenvalues;
        let mut rows: Vec<usize> =
            (0..e.len()).filter(|&i| !self.unstable_only || e[i].damping_ratio < self.options.zeta).collect();
        if self.sort == SortKey::Frequency {
            rows.sort_by(|&a, &b| e[a].frequency_hz.total_cmp(&e[b].frequency_hz));
        }
        rows
    }

    fn keyboard(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let (space, up, down, left, right, plus, minus, f11, escape) = ctx.input(|i| {
            (
                i.key_pressed(egui::Key::Space),
                i.key_pressed(egui::Key::ArrowUp),
                i.key_pressed(egui::Key::ArrowDown),
                i.key_pressed(egui::Key::ArrowLeft),
                i.key_pressed(egui::Key::ArrowRight),
                i.key_pressed(egui::Key::Plus) || i.key_pressed(egui::Key::Equals),
                i.key_pressed(egui::Key::Minus),
                i.key_pressed(egui::Key::F11),
                i.key_pressed(egui::Key::Escape),
            )
        });
        if space {
            self.display.playing = !self.display.playing;
        }
        if up || down {
            let rows = self.rows();
            let at = self.selected.and_then(|s| rows.iter().position(|&r| r == s));
            let next = match at {
                Some(p) if up => p.saturating_sub(1),
                Some(p) => (p + 1).min(rows.len().saturating_sub(1)),
                None => 0,
            };
            if let Some(&r) = rows.get(next) {
                self.select(r);
            }
        }
        let step = std::f64::consts::TAU / 24.0;
        if left {
            self.display.theta -= step;
        }
        if right {
            self.display.theta += step;
        }
        if plus {
            self.display.amplitude = (self.display.amplitude * 1.25).min(20.0);
        }
        if minus {
            self.display.amplitude = (self.display.amplitude / 1.25).max(0.05);
        }
        if f11 {
            self.presentation = !self.presentation;
        }
        if escape && self.presentation {
            self.presentation = false;
        }
    }

    fn select(&mut self, index: usize) {
        self.selected = Some(index);
        self.request_shape();
    }

    fn animate(&mut self, ctx: &egui::Context) {
        let now = Instant::now();
        if let Some(last) = self.last_frame {
            let dt = now.duration_since(last).as_secs_f64();
            self.frame_times.push(dt);
            if self.frame_times.len() > 120 {
                self.frame_times.remove(0);
            }
            if self.display.playing {
                self.display.theta += std::f64::consts::TAU * self.display.speed * dt.min(0.25);
                let period = if self.display.growth { GROWTH_CYCLES } else { 1.0 } * std::f64::consts::TAU;
                self.display.theta = self.display.theta.rem_euclid(period);
            }
        }
        self.last_frame = Some(now);
        if self.display.playing || self.benchmark.is_some() {
            ctx.request_repaint();
        }
    }

    /// Frames per second: the median over the last frames.
    fn fps(&self) -> Option<f64> {
        median(&self.frame_times).map(|t| 1.0 / t)
    }

    fn top_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.label("Scenario:");
            let current = self.open_path.clone();
            egui::ComboBox::from_id_salt("scenario").selected_text(&current).show_ui(ui, |ui| {
                for f in self.scenario_files.clone() {
                    let name = f.display().to_string();
                    if ui.selectable_label(name == current, &name).clicked() {
                        self.open(&name);
                    }
                }
            });
            let edit = ui.add(egui::TextEdit::singleline(&mut self.open_path).desired_width(180.0));
            if ui.button("Open").clicked() || (edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter))) {
                let path = self.open_path.clone();
                self.open(&path);
            }
            if ui.add_enabled(!self.dialogs.is_open(), egui::Button::new("Browse…")).clicked() {
                let start = Path::new(&self.open_path).parent().filter(|p| p.is_dir()).unwrap_or(Path::new("."));
                self.dialogs.open(Pick::Scenario, start, wake(ui.ctx()));
            }
            if ui.button("Reset to scenario").clicked() {
                self.edit = self.loaded.clone();
                self.band = self.options.band;
                self.resolve();
            }
            ui.separator();
            ui.toggle_value(&mut self.presentation, "Presentation (F11)");
            ui.toggle_value(&mut self.teaching, "Teaching: 2-DOF model");
            if ui
                .button("Teaching preset")
                .on_hover_text("presentation mode, the 2-DOF model below the full one")
                .clicked()
            {
                self.teaching_preset();
            }
            ui.separator();
            ui.label("Export to");
            ui.add(egui::TextEdit::singleline(&mut self.export_dir).desired_width(120.0));
            if ui
                .add_enabled(!self.dialogs.is_open(), egui::Button::new("…"))
                .on_hover_text("choose the folder")
                .clicked()
            {
                self.dialogs.open(Pick::ExportFolder, Path::new("."), wake(ui.ctx()));
            }
            if ui.button("PNG view").clicked() {
                self.note = Some(self.export_png());
            }
            if ui.button("GIF mode").clicked() {
                self.note = Some(self.export_gif());
            }
            if ui.button("CSV table").clicked() {
                self.note = Some(self.export_csv());
            }
        });
    }

    /// For a classroom: presentation mode, the most unstable mode on the
    /// whole wheelset, and the two-degree-of-freedom model beside it.
    fn teaching_preset(&mut self) {
        self.presentation = true;
        self.teaching = true;
        self.display.playing = true;
        if let Some(view) = &mut self.view {
            view.preset(ViewPreset::Wheelset);
        }
        if self.current().is_some_and(|s| !s.solution.eigenvalues.is_empty()) {
            self.select(0);
        }
    }

    /// Takes the answer of a file dialog once the user has given it.
    fn take_dialog_answer(&mut self) {
        match self.dialogs.answer() {
            Some((Pick::Scenario, Some(path))) => self.open(&path.display().to_string()),
            Some((Pick::ExportFolder, Some(path))) => self.export_dir = path.display().to_string(),
            Some((_, None)) => {
                self.note =
                    Some("no file chosen (the dialog needs xdg-desktop-portal or zenity; a path can be typed)".into())
            }
            None => {}
        }
    }

    /// Loads a scenario file; a bad file is an error in the status bar and
    /// the current one stays.
    fn open(&mut self, path: &str) {
        match Scenario::load(path, &[]) {
            Ok(s) => {
                self.open_path = path.to_string();
                self.loaded = s.clone();
                self.edit = s;
                self.resolve();
            }
            Err(e) => self.note = Some(format!("error: {e}")),
        }
    }

    fn export_target(&self, name: &str) -> Result<PathBuf, String> {
        let dir = PathBuf::from(&self.export_dir);
        crate::output::create_dir(&dir).map_err(|e| e.to_string())?;
        Ok(dir.join(name))
    }

    fn export_png(&mut self) -> String {
        let result = (|| {
            let path = self.export_target("view.png")?;
            let view = self.view.as_mut().ok_or("no 3D view")?;
            let (w, h) = view.last_size;
            let image = view.snapshot(&self.display, w.max(16), h.max(16))?;
            crate::output::write_atomic(&path, |w| {
                image.write_to(w, image::ImageFormat::Png).map_err(std::io::Error::other)
            })
            .map_err(|e| e.to_string())?;
            Ok::<_, String>(format!("wrote {}", path.display()))
        })();
        result.unwrap_or_else(|e| format!("error: {e}"))
    }

    fn export_gif(&mut self) -> String {
        let result = (|| {
            let gif = self.export_target("mode.gif")?;
            let stamp = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
            let frames = self.export_target(&format!("frames-{stamp}"))?;
            let display = Display { theta: 0.0, ..self.display.clone() };
            self.view.as_mut().ok_or("no 3D view")?.export_cycle(&display, 24, &frames, &gif)
        })();
        result.map_or_else(|e| format!("error: {e}"), |s| format!("wrote {s}"))
    }

    fn export_csv(&mut self) -> String {
        let result = (|| {
            let path = self.export_target("modes.csv")?;
            let sol = self.current().ok_or("no solution yet")?;
            crate::export::solution_csv(&path, &sol.solution, self.options.zeta).map_err(|e| e.to_string())?;
            Ok::<_, String>(format!("wrote {}", path.display()))
        })();
        result.unwrap_or_else(|e| format!("error: {e}"))
    }

    fn parameters(&mut self, ui: &mut egui::Ui) {
        ui.heading("Parameters");
        let mut resolve = false;
        let mut rebuild = false;
        let s = &mut self.edit;
        egui::Grid::new("parameters").num_columns(2).show(ui, |ui| {
            let velocity = s.friction.velocity.enabled;
            let label = ui.label("friction μ");
            resolve |= ui
                .add_enabled(!velocity, egui::Slider::new(&mut s.friction.mu, 0.0..=1.0))
                .labelled_by(label.id)
                .changed();
            ui.end_row();
            ui.label("friction–velocity law");
            resolve |= ui.checkbox(&mut s.friction.velocity.enabled, "on").changed();
            ui.end_row();
            if velocity {
                ui.label("  μ_s");
                resolve |= ui.add(egui::Slider::new(&mut s.friction.velocity.mu_static, 0.0..=1.0)).changed();
                ui.end_row();
                ui.label("  μ_k");
                resolve |= ui.add(egui::Slider::new(&mut s.friction.velocity.mu_kinetic, 0.0..=1.0)).changed();
                ui.end_row();
                ui.label("  d_c [s/m]");
                resolve |= ui.add(egui::Slider::new(&mut s.friction.velocity.decay, 0.0..=50.0)).changed();
                ui.end_row();
                let at = s.friction_at_slip();
                ui.label("");
                ui.label(format!("μ = {:.3}, α = {:.3} s/m at V = {:.3} m/s", at.mu, at.slope, at.sliding_speed));
                ui.end_row();
            }
            // Stiffness and cutoff changes redo the normal modes: solved when the drag ends.
            let mut structural =
                |ui: &mut egui::Ui, label: &str, value: &mut f64, range: std::ops::RangeInclusive<f64>, log: bool| {
                    ui.label(label);
                    let r = ui.add(egui::Slider::new(value, range).logarithmic(log));
                    rebuild |= (r.changed() && !r.dragged()) || r.drag_stopped();
                    ui.end_row();
                };
            structural(ui, "sleeper k_V [N/m]", &mut s.sleeper.k_v, 1e6..=1e9, true);
            structural(ui, "sleeper k_L [N/m]", &mut s.sleeper.k_l, 1e6..=1e9, true);
            ui.label("sleeper C_V [N s/m]");
            resolve |= ui.add(egui::Slider::new(&mut s.sleeper.c_v, 0.0..=2e5)).changed();
            ui.end_row();
            ui.label("sleeper C_L [N s/m]");
            resolve |= ui.add(egui::Slider::new(&mut s.sleeper.c_l, 0.0..=2e5)).changed();
            ui.end_row();
            structural(ui, "mode cutoff [Hz]", &mut s.analysis.cutoff_hz, 1300.0..=4000.0, false);
            ui.label("band [Hz]");
            ui.horizontal(|ui| {
                let min = ui.label("min");
                let r = ui.add(egui::DragValue::new(&mut self.band.0).range(0.0..=5000.0).speed(5.0));
                resolve |= r.labelled_by(min.id).changed();
                let max = ui.label("band max");
                let r = ui.add(egui::DragValue::new(&mut self.band.1).range(0.0..=5000.0).speed(5.0));
                resolve |= r.labelled_by(max.id).changed();
            });
            ui.end_row();
        });
        if resolve || rebuild {
            self.resolve();
        }
        ui.separator();
        ui.heading("Display");
        let d = &mut self.display;
        ui.horizontal(|ui| {
            if ui.button(if d.playing { "pause" } else { "play" }).clicked() {
                d.playing = !d.playing;
            }
            ui.checkbox(&mut d.ghost, "ghost");
            ui.checkbox(&mut d.growth, "growth e^σt");
        });
        ui.horizontal(|ui| {
            ui.checkbox(&mut d.sleepers, "sleepers");
            ui.checkbox(&mut d.springs, "springs")
                .on_hover_text("the sleeper supports' springs, stretched by the mode");
        });
        ui.add(egui::Slider::new(&mut d.speed, 0.05..=3.0).logarithmic(true).text("cycles/s"));
        ui.add(egui::Slider::new(&mut d.amplitude, 0.05..=20.0).logarithmic(true).text("amplitude ×"));
        let period = if d.growth { GROWTH_CYCLES } else { 1.0 } * std::f64::consts::TAU;
        ui.add(egui::Slider::new(&mut d.theta, 0.0..=period).text("phase θ [rad]"));
        ui.horizontal(|ui| {
            ui.label("colour");
            ui.selectable_value(&mut d.colour, ColourBy::Displacement, "|u(θ)|");
            ui.selectable_value(&mut d.colour, ColourBy::Amplitude, "|φ|");
            ui.selectable_value(&mut d.colour, ColourBy::Plain, "plain");
        });
        ui.horizontal_wrapped(|ui| {
            ui.label("camera");
            for preset in ViewPreset::ALL {
                if ui.button(preset.name()).clicked() {
                    if let Some(v) = &mut self.view {
                        v.preset(preset);
                    }
                }
            }
        });
    }

    fn mode_table(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.heading("Modes");
            ui.checkbox(&mut self.unstable_only, "unstable only");
            ui.label("sort:");
            ui.selectable_value(&mut self.sort, SortKey::Damping, "ζ");
            ui.selectable_value(&mut self.sort, SortKey::Frequency, "f");
        });
        let rows = self.rows();
        let Some(sol) = self.current() else {
            ui.label("no solution yet");
            return;
        };
        let eigenvalues = sol.solution.eigenvalues.clone();
        let locations = sol.solution.locations.clone();
        let zeta = self.options.zeta;
        let mut clicked = None;
        egui::ScrollArea::vertical().auto_shrink(false).show(ui, |ui| {
            egui::Grid::new("modes").striped(true).num_columns(6).show(ui, |ui| {
                for h in ["#", "f [Hz]", "ζ", "λ [mm]", "H / L / W %", ""] {
                    ui.strong(h)
                        .on_hover_text("H / L / W: share of kinetic energy in the high rail, low rail, wheelset");
                }
                ui.end_row();
                for &i in &rows {
                    let e = &eigenvalues[i];
                    let unstable = e.damping_ratio < zeta;
                    let text = |s: String| {
                        let t = egui::RichText::new(s).monospace();
                        if unstable {
                            t.color(egui::Color32::from_rgb(200, 40, 30))
                        } else {
                            t
                        }
                    };
                    let chosen = self.selected == Some(i);
                    if ui.selectable_label(chosen, text(format!("{}", i + 1))).clicked() {
                        clicked = Some(i);
                    }
                    ui.label(text(format!("{:9.3}", e.frequency_hz)));
                    ui.label(text(format!("{:+.5}", e.damping_ratio)));
                    ui.label(text(format!("{:7.2}", e.wavelength * 1e3)));
                    let s = locations.get(i).copied().unwrap_or(EnergyShares {
                        high_rail: f64::NAN,
                        low_rail: f64::NAN,
                        wheelset: f64::NAN,
                    });
                    let [h, l, w] = s.to_array();
                    ui.label(text(format!("{:3.0} {:3.0} {:3.0}", 100.0 * h, 100.0 * l, 100.0 * w)));
                    ui.label(if unstable { "unstable" } else { "" });
                    ui.end_row();
                }
            });
        });
        if let Some(i) = clicked {
            self.select(i);
        }
    }

    /// The 2-DOF model beside the full model's most negative ζ from the μ
    /// sweep; the panel's μ slider drives the full model too.
    fn teaching_panel(&mut self, ui: &mut egui::Ui) {
        let full: Vec<[f64; 2]> = self
            .sweep
            .iter()
            .flatten()
            .filter_map(|p| p.eigenvalues.iter().map(|e| e.damping_ratio).min_by(f64::total_cmp).map(|z| [p.mu, z]))
            .collect();
        let editable = !self.edit.friction.velocity.enabled;
        if super::teaching::ui(ui, &mut self.edit.friction.mu, editable, &full, self.options.zeta) {
            self.resolve();
        }
    }

    fn plots(&mut self, ui: &mut egui::Ui) {
        let Some(sol) = self.current() else { return };
        let eigenvalues = sol.solution.eigenvalues.clone();
        let (mu, band) = (sol.parameters.mu, sol.solution.band);
        let zeta = self.options.zeta;
        let selected = self.selected;
        let mut pick = None;
        let height = ui.available_height().max(160.0);
        ui.columns(2, |cols| {
            cols[0].label(format!(
                "Stability map: ζ against f, {} modes in {:.0}–{:.0} Hz",
                eigenvalues.len(),
                band.low(),
                band.high()
            ));
            let points: Vec<[f64; 2]> = eigenvalues.iter().map(|e| [e.frequency_hz, e.damping_ratio]).collect();
            let response = Plot::new("stability map")
                .height(height - 24.0)
                .x_axis_label("f [Hz]")
                .y_axis_label("ζ")
                .legend(Legend::default())
                .show(&mut cols[0], |p| {
                    let (unstable, stable): (Vec<[f64; 2]>, Vec<[f64; 2]>) = points.iter().partition(|q| q[1] < zeta);
                    p.points(Points::new("stable", PlotPoints::from(stable)).radius(2.5).color(egui::Color32::GRAY));
                    p.points(
                        Points::new("unstable", PlotPoints::from(unstable))
                            .radius(3.5)
                            .color(egui::Color32::from_rgb(220, 50, 40)),
                    );
                    if let Some(e) = selected.and_then(|i| eigenvalues.get(i)) {
                        p.points(
                            Points::new("selected", PlotPoints::from(vec![[e.frequency_hz, e.damping_ratio]]))
                                .radius(6.0)
                                .filled(false)
                                .color(egui::Color32::from_rgb(230, 120, 0)),
                        );
                    }
                    p.hline(HLine::new(format!("ζ = {zeta}"), zeta).color(egui::Color32::from_rgb(200, 40, 30)));
                    let clicked = p.response().clicked();
                    let pointer = p.response().interact_pointer_pos().or(p.response().hover_pos());
                    (
                        clicked,
                        pointer.map(|pos| {
                            points
                                .iter()
                                .map(|q| p.screen_from_plot(egui_plot::PlotPoint::new(q[0], q[1])).distance(pos))
                                .collect::<Vec<f32>>()
                        }),
                    )
                });
            if let (true, Some(distances)) = response.inner {
                pick = distances
                    .iter()
                    .enumerate()
                    .filter(|(_, d)| **d < 12.0)
                    .min_by(|a, b| a.1.total_cmp(b.1))
                    .map(|(i, _)| i);
            }
            match &self.sweep {
                None => {
                    cols[1].label("μ sweep: computing in the background…");
                }
                Some(points) => {
                    cols[1].label("μ sweep: ζ of every mode in the band against μ");
                    let series: Vec<[f64; 2]> = points
                        .iter()
                        .flat_map(|p| p.eigenvalues.iter().map(move |e| [p.mu, e.damping_ratio]))
                        .collect();
                    Plot::new("mu sweep")
                        .height(height - 24.0)
                        .x_axis_label("μ")
                        .y_axis_label("ζ")
                        .legend(Legend::default())
                        .show(&mut cols[1], |p| {
                            p.points(Points::new("modes", PlotPoints::from(series)).radius(1.5));
                            p.hline(
                                HLine::new(format!("ζ = {zeta}"), zeta).color(egui::Color32::from_rgb(200, 40, 30)),
                            );
                            p.vline(VLine::new(format!("μ = {mu:.3}"), mu).color(egui::Color32::from_rgb(230, 120, 0)));
                        });
                }
            }
        });
        if let Some(i) = pick {
            self.select(i);
        }
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            let progress = self.solves.progress();
            match progress.running {
                Some((_, elapsed)) => {
                    ui.spinner();
                    ui.label(format!("solving: {} ({:.1} s)", progress.stage, elapsed.as_secs_f64()));
                }
                None if self.asked.is_empty() => {
                    if let (Some(e), Some(l)) = (self.solution.elapsed, self.latency) {
                        ui.label(format!("done in {} ms (μ change to table: {} ms)", e.as_millis(), l.as_millis()));
                    }
                }
                None => {
                    ui.spinner();
                    ui.label("queued");
                }
            }
            if let Some(sol) = self.current() {
                ui.separator();
                ui.label(format!(
                    "{}: μ {:.3}, {} modes, {} unstable",
                    sol.scenario.name,
                    sol.parameters.mu,
                    sol.solution.eigenvalues.len(),
                    sol.solution.eigenvalues.iter().filter(|e| e.damping_ratio < self.options.zeta).count()
                ));
            }
            if let Some(mode) = &self.shape {
                let [h, l, w] = mode.location.to_array();
                ui.separator();
                ui.label(format!(
                    "shown: {:.2} Hz, ζ {:+.5}, λ {:.1} mm; energy high rail {:.0} %, low rail {:.0} %, wheelset {:.0} %",
                    mode.eigenvalue.frequency_hz,
                    mode.eigenvalue.damping_ratio,
                    mode.eigenvalue.wavelength * 1e3,
                    h * 100.0,
                    l * 100.0,
                    w * 100.0
                ));
            }
            if let Some(fps) = self.fps() {
                ui.separator();
                ui.label(format!("{fps:.0} fps"));
            }
            if let Some(e) = self.status_error() {
                ui.separator();
                ui.colored_label(egui::Color32::from_rgb(200, 40, 30), e);
            }
            if let Some(note) = &self.note {
                ui.separator();
                ui.label(note);
            }
        });
    }

    fn central(&mut self, ui: &mut egui::Ui) {
        if self.presentation {
            if let Some(mode) = &self.shape {
                ui.heading(format!(
                    "{:.1} Hz   ζ = {:+.4}   λ = {:.1} mm   μ = {:.2}    (space: play, up/down: mode, left/right: phase, +/-: amplitude, Esc: exit)",
                    mode.eigenvalue.frequency_hz,
                    mode.eigenvalue.damping_ratio,
                    mode.eigenvalue.wavelength * 1e3,
                    self.current().map_or(f64::NAN, |s| s.parameters.mu),
                ));
            }
        }
        match &mut self.view {
            Some(view) => view.ui(ui, &self.display),
            None => {
                ui.label(self.view_error.clone().unwrap_or_default());
            }
        }
    }

    fn run_benchmark(&mut self, ctx: &egui::Context) {
        let Some(step) = self.benchmark.take() else { return };
        let bench = self.options.benchmark.clone().expect("a benchmark step needs its options");
        self.benchmark = Some(match step {
            BenchmarkStep::WaitFirst if self.shape.is_some() => {
                self.edit.friction.mu = (self.edit.friction.mu + 0.05).min(2.0);
                self.resolve();
                BenchmarkStep::WaitResolve { asked: Instant::now(), id: self.solves.latest_id() }
            }
            BenchmarkStep::WaitResolve { asked, id } if self.solution.id >= id => {
                BenchmarkStep::Frames { left: bench.frames, latency: asked.elapsed(), times: Vec::new() }
            }
            BenchmarkStep::Frames { left: 0, latency, times } => {
                let slot = Arc::clone(&self.screenshot);
                ctx.request_screenshot(move |image| *slot.lock().expect("screenshot slot") = Some(image));
                BenchmarkStep::Screenshot { latency, times }
            }
            BenchmarkStep::Frames { left, latency, mut times } => {
                times.extend(self.frame_times.last().copied());
                BenchmarkStep::Frames { left: left - 1, latency, times }
            }
            BenchmarkStep::Screenshot { latency, times } => {
                let image = self.screenshot.lock().expect("screenshot slot").take();
                match image {
                    Some(image) => {
                        let result = save_color_image(&image, &bench.screenshot);
                        let fps = median(&times).map_or(f64::NAN, |t| 1.0 / t);
                        println!(
                            "viewer benchmark: {} frames, median {:.1} fps at {}x{} ({}); μ change to updated table {} ms; screenshot {}",
                            times.len(),
                            fps,
                            image.size[0],
                            image.size[1],
                            self.view.as_ref().map_or("no view".into(), |v| v.adapter()),
                            latency.as_millis(),
                            match result {
                                Ok(()) => bench.screenshot.display().to_string(),
                                Err(e) => format!("failed: {e}"),
                            }
                        );
                        ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                        BenchmarkStep::Screenshot { latency, times }
                    }
                    None => BenchmarkStep::Screenshot { latency, times },
                }
            }
            other => other,
        });
    }
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frame(ui);
    }
}

impl ViewerApp {
    /// One frame of the whole window.
    pub fn frame(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.take_replies();
        self.take_dialog_answer();
        self.keyboard(&ctx);
        self.animate(&ctx);
        if self.solves.progress().running.is_some() || !self.asked.is_empty() {
            ctx.request_repaint_after(Duration::from_millis(100));
        }
        ctx.set_zoom_factor(if self.presentation { 1.6 } else { 1.0 });
        if !self.presentation {
            egui::Panel::top("top").show(ui, |ui| self.top_bar(ui));
        }
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        if !self.presentation {
            egui::Panel::bottom("plots")
                .resizable(true)
                .default_size(260.0)
                .min_size(160.0)
                .show(ui, |ui| self.plots(ui));
            egui::Panel::left("parameters").resizable(true).default_size(300.0).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.parameters(ui));
            });
            egui::Panel::right("modes").resizable(true).default_size(330.0).show(ui, |ui| self.mode_table(ui));
        }
        if self.teaching {
            // Beside the 3D view, so that both stay tall enough to read from the back of a room.
            let width = 0.42 * ui.available_width();
            egui::Panel::right("teaching").exact_size(width).show(ui, |ui| self.teaching_panel(ui));
        }
        egui::CentralPanel::default().show(ui, |ui| self.central(ui));
        if self.benchmark.is_some() {
            self.run_benchmark(&ctx);
        }
    }
}

/// Repaints the window from another thread (a solver reply, a dialog answer).
fn wake(ctx: &egui::Context) -> impl Fn() + Send + 'static {
    let ctx = ctx.clone();
    move || ctx.request_repaint()
}

fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

fn save_color_image(image: &egui::ColorImage, path: &Path) -> Result<(), String> {
    let [w, h] = image.size;
    let rgba: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
    let buffer = image::RgbaImage::from_raw(w as u32, h as u32, rgba).ok_or("screenshot has the wrong size")?;
    crate::output::write_atomic(path, |w| buffer.write_to(w, image::ImageFormat::Png).map_err(std::io::Error::other))
        .map_err(|e| e.to_string())
}

/// The scenario files shipped in `dir` (sorted), for the picker.
fn scenario_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                // Geometry-only files (profiles, the wheelset) are not scenarios.
                .filter(|p| Scenario::load(&p.display().to_string(), &[]).is_ok())
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}
