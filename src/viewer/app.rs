//! The viewer's window: parameters on the left, the animated mode in the
//! middle, the mode table on the right, the stability map and the μ sweep
//! below, the status bar at the bottom. Every solve runs on a solver thread;
//! the UI only submits requests and takes replies.
//!
//! `ViewerApp` composes: the panels read the session and return actions,
//! which it applies; it owns what only the window has, the 3D view and how
//! it is displayed.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use eframe::{egui, egui_wgpu};

use crate::render::caption::mode_caption;
use crate::render::ViewPreset;
use crate::solver::analysis::stability::ComplexEigenvalue;
use crate::solver::scenario::{RailBeam, Scenario};

use super::action::{self, Action};
use super::benchmark::{Benchmark, BenchmarkRun};
use super::median;
use super::panels::mode_table::ModeTable;
use super::panels::status_bar::StatusBar;
use super::panels::top_bar::TopBar;
use super::panels::{parameters, plots, teaching};
use super::session::{Session, SessionAction};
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

pub struct ViewerApp {
    session: Session,
    top_bar: TopBar,
    mode_table: ModeTable,
    status_bar: StatusBar,
    display: Display,
    view: Option<ModeView>,
    view_error: Option<String>,
    presentation: bool,
    teaching: bool,
    last_frame: Option<Instant>,
    frame_times: Vec<f64>,
    benchmark: Option<BenchmarkRun>,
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
        let mut app = ViewerApp {
            session: Session::new(ctx, loaded, options.band, options.zeta),
            top_bar: TopBar::new(&options.scenario_path),
            mode_table: ModeTable::default(),
            status_bar: StatusBar::default(),
            display: Display::default(),
            view,
            view_error,
            presentation: options.presentation,
            teaching: options.teaching,
            last_frame: None,
            frame_times: Vec::new(),
            benchmark: options.benchmark.map(BenchmarkRun::new),
        };
        if options.teaching {
            app.apply(Action::TeachingPreset);
        }
        Ok(app)
    }

    /// The mode table as shown: eigenvalues in display order.
    pub fn table(&self) -> Vec<ComplexEigenvalue> {
        let rows = self.mode_table.rows(&self.session);
        self.session.current().map(|s| rows.iter().map(|&i| s.solution.eigenvalues[i]).collect()).unwrap_or_default()
    }

    /// μ of the solution shown.
    pub fn solved_mu(&self) -> Option<f64> {
        self.session.current().map(|s| s.parameters.mu)
    }

    /// The rails' beam theory of the solution shown.
    pub fn solved_rail_beam(&self) -> Option<RailBeam> {
        self.session.current().map(|s| s.scenario.track.rail_beam)
    }

    /// The eigenvalue of the mode drawn.
    pub fn shown_mode(&self) -> Option<ComplexEigenvalue> {
        self.session.shape.as_ref().map(|m| m.eigenvalue)
    }

    /// The error the status bar shows, if any.
    pub fn status_error(&self) -> Option<String> {
        self.session
            .status_error()
            .or_else(|| self.view_error.clone())
            .or_else(|| self.view.as_ref().and_then(|v| v.error.clone()))
    }

    /// Whether a solve or a shape is still to come.
    pub fn busy(&self) -> bool {
        self.session.busy()
    }

    fn apply_all(&mut self, actions: impl IntoIterator<Item = impl Into<Action>>) {
        for action in actions {
            self.apply(action.into());
        }
    }

    fn apply(&mut self, action: Action) {
        match action {
            Action::Session(action) => self.session.apply(action),
            Action::Display(display) => self.display = display,
            Action::TogglePlay => self.display.playing = !self.display.playing,
            Action::Phase(step) => self.display.theta += step,
            Action::LargerAmplitude => self.display.amplitude = (self.display.amplitude * 1.25).min(20.0),
            Action::SmallerAmplitude => self.display.amplitude = (self.display.amplitude / 1.25).max(0.05),
            Action::Camera(preset) => {
                if let Some(view) = &mut self.view {
                    view.preset(preset);
                }
            }
            Action::PreviousMode => self.select_neighbour(true),
            Action::NextMode => self.select_neighbour(false),
            Action::TogglePresentation => self.presentation = !self.presentation,
            Action::EndPresentation => self.presentation = false,
            Action::ToggleTeaching => self.teaching = !self.teaching,
            Action::TeachingPreset => {
                self.presentation = true;
                self.teaching = true;
                self.display.playing = true;
                self.apply(Action::Camera(ViewPreset::Wheelset));
                if self.session.current().is_some_and(|s| !s.solution.eigenvalues.is_empty()) {
                    self.session.apply(SessionAction::Select(0));
                }
            }
            Action::Open(path) => match self.session.open(&path) {
                Ok(()) => self.top_bar.opened(path),
                Err(e) => self.status_bar.note(format!("error: {e}")),
            },
            Action::Note(note) => self.status_bar.note(note),
            Action::ExportPng(dir) => {
                let note = self.export_png(&dir);
                self.status_bar.note(note);
            }
            Action::ExportGif(dir) => {
                let note = self.export_gif(&dir);
                self.status_bar.note(note);
            }
            Action::ExportCsv(dir) => {
                let note = self.export_csv(&dir);
                self.status_bar.note(note);
            }
        }
    }

    /// Selects the mode in the table row above (`up`) or below the selected one.
    fn select_neighbour(&mut self, up: bool) {
        if let Some(index) = self.mode_table.neighbour(&self.session, up) {
            self.session.apply(SessionAction::Select(index));
        }
    }

    /// Shows what arrived from the solver threads in the 3D view: a new
    /// structure undeformed, then a new mode shape on it.
    fn take_replies(&mut self) {
        let changes = self.session.take_replies();
        let (Some(view), Some(sol)) = (&mut self.view, self.session.current()) else { return };
        if changes.structure {
            view.show(&sol.structure, None);
        }
        if let (true, Some(mode)) = (changes.shape, &self.session.shape) {
            let growth = mode.eigenvalue.real / mode.eigenvalue.imag;
            view.show(&sol.structure, Some((&mode.shape, growth)));
        }
    }

    /// Advances the phase while playing and records the frame time.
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

    fn export_png(&mut self, dir: &Path) -> String {
        let result = (|| {
            let path = export_target(dir, "view.png")?;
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

    fn export_gif(&mut self, dir: &Path) -> String {
        let result = (|| {
            let gif = export_target(dir, "mode.gif")?;
            let stamp = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
            let frames = export_target(dir, &format!("frames-{stamp}"))?;
            let display = Display { theta: 0.0, ..self.display.clone() };
            self.view.as_mut().ok_or("no 3D view")?.export_cycle(&display, 24, &frames, &gif)
        })();
        result.map_or_else(|e| format!("error: {e}"), |s| format!("wrote {s}"))
    }

    fn export_csv(&self, dir: &Path) -> String {
        let result = (|| {
            let path = export_target(dir, "modes.csv")?;
            let sol = self.session.current().ok_or("no solution yet")?;
            crate::export::solution_csv(&path, &sol.solution, self.session.zeta).map_err(|e| e.to_string())?;
            Ok::<_, String>(format!("wrote {}", path.display()))
        })();
        result.unwrap_or_else(|e| format!("error: {e}"))
    }

    /// The 3D view under the mode's caption (the exported frames' own), large
    /// in presentation mode with its keys.
    fn central(&mut self, ui: &mut egui::Ui) {
        if let Some(mode) = &self.session.shape {
            let mu = self.session.current().map_or(f64::NAN, |s| s.parameters.mu);
            let [what, values] = mode_caption(&self.session.edit.name, mu, &mode.eigenvalue);
            if self.presentation {
                ui.heading(format!(
                    "{values}    (space: play, up/down: mode, left/right: phase, +/-: amplitude, Esc: exit)"
                ));
            } else {
                ui.label(format!("{what} · {values}"));
            }
        }
        match &mut self.view {
            Some(view) => view.ui(ui, &self.display),
            None => {
                ui.label(self.view_error.clone().unwrap_or_default());
            }
        }
    }

    /// One frame of the whole window.
    pub fn frame(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.take_replies();
        let answer = self.top_bar.take_dialog_answer();
        self.apply_all(answer);
        self.apply_all(action::keys(&ctx));
        self.animate(&ctx);
        if self.session.solving() {
            ctx.request_repaint_after(Duration::from_millis(100));
        }
        ctx.set_zoom_factor(if self.presentation { 1.6 } else { 1.0 });
        if !self.presentation {
            let (presentation, teaching) = (self.presentation, self.teaching);
            let actions = egui::Panel::top("top").show(ui, |ui| self.top_bar.ui(ui, presentation, teaching)).inner;
            self.apply_all(actions);
        }
        let (fps, error) = (self.fps(), self.status_error());
        let force =
            egui::Panel::bottom("status").show(ui, |ui| self.status_bar.ui(ui, &self.session, fps, error)).inner;
        self.apply_all(force);
        if !self.presentation {
            let pick = egui::Panel::bottom("plots")
                .resizable(true)
                .default_size(250.0)
                .min_size(230.0)
                .show(ui, |ui| plots::ui(ui, &self.session))
                .inner;
            self.apply_all(pick);
            let actions = egui::Panel::left("parameters")
                .resizable(true)
                .default_size(300.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| parameters::ui(ui, &self.session, &self.display)).inner
                })
                .inner;
            self.apply_all(actions);
            let pick = egui::Panel::right("modes")
                .resizable(true)
                .default_size(330.0)
                .show(ui, |ui| self.mode_table.ui(ui, &self.session))
                .inner;
            self.apply_all(pick);
        }
        if self.teaching {
            // Beside the 3D view, so that both stay tall enough to read from the back of a room.
            let width = 0.42 * ui.available_width();
            let actions =
                egui::Panel::right("teaching").exact_size(width).show(ui, |ui| teaching::ui(ui, &self.session)).inner;
            self.apply_all(actions);
        }
        egui::CentralPanel::default().show(ui, |ui| self.central(ui));
        if let Some(benchmark) = &mut self.benchmark {
            benchmark.step(&ctx, &mut self.session, self.view.as_ref(), self.frame_times.last().copied());
        }
    }
}

/// `name` in the export folder `dir`, which is made if need be.
fn export_target(dir: &Path, name: &str) -> Result<PathBuf, String> {
    crate::output::create_dir(dir).map_err(|e| e.to_string())?;
    Ok(dir.join(name))
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.frame(ui);
    }
}
