//! The status bar: what the solver is doing, the solution and the mode
//! shown, the frame rate, the newest error, and the last note (an export's
//! result, a dialog that was cancelled).

use eframe::egui;

use crate::viewer::session::{Session, SessionAction};

#[derive(Default)]
pub struct StatusBar {
    note: Option<String>,
}

impl StatusBar {
    /// Shows `note` in place of the last one.
    pub fn note(&mut self, note: String) {
        self.note = Some(note);
    }

    /// Returns `Force` when the user confirms a scenario the size estimate
    /// refused.
    pub fn ui(
        &self,
        ui: &mut egui::Ui,
        session: &Session,
        fps: Option<f64>,
        error: Option<String>,
    ) -> Option<SessionAction> {
        let mut action = None;
        ui.horizontal_wrapped(|ui| {
            if let Some(refusal) = &session.refused {
                ui.colored_label(ui.visuals().warn_fg_color, format!("not solved: {refusal}"));
                if ui.button("solve anyway").on_hover_text("build and solve it all the same (--force)").clicked() {
                    action = Some(SessionAction::Force);
                }
                ui.separator();
            }
            let progress = session.solves.progress();
            match progress.running {
                Some((_, elapsed)) => {
                    ui.spinner();
                    ui.label(format!("solving: {} ({:.1} s)", progress.stage, elapsed.as_secs_f64()));
                    if let Some(estimate) = &session.estimate {
                        ui.label(format!("new model: {estimate}"))
                            .on_hover_text("estimated from the scenario's keys before meshing (src/solver/model/size.rs)");
                    }
                }
                None if !session.unanswered() => {
                    if let (Some(e), Some(l)) = (session.solution.elapsed, session.latency) {
                        ui.label(format!("done in {} ms (μ change to table: {} ms)", e.as_millis(), l.as_millis()));
                    }
                }
                None => {
                    ui.spinner();
                    ui.label("queued");
                }
            }
            if let Some(sol) = session.current() {
                ui.separator();
                ui.label(format!(
                    "{}: μ {:.3}, {} modes, {} unstable",
                    sol.scenario.name,
                    sol.parameters.mu,
                    sol.solution.eigenvalues.len(),
                    sol.solution.eigenvalues.iter().filter(|e| e.damping_ratio < session.zeta).count()
                ));
                let outside = &sol.solution.outside;
                let growing = if outside.growing == 0 {
                    format!("{} outside the band, none growing", outside.count)
                } else {
                    format!(
                        "{} outside the band, {} growing (largest Re λ {:.3e} 1/s at {:.0} Hz)",
                        outside.count, outside.growing, outside.largest_growth, outside.largest_growth_hz
                    )
                };
                let text = ui.label(growing);
                if outside.growing > 0 {
                    text.on_hover_text("eigenvalues with Re λ > 0 that the band does not show (real ones included)");
                }
                if let Some(warning) = sol.solution.statics.roll_warning() {
                    ui.colored_label(egui::Color32::from_rgb(200, 120, 0), "static state does not close")
                        .on_hover_text(warning);
                }
            }
            if let Some(mode) = &session.shape {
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
            if let Some(fps) = fps {
                ui.separator();
                ui.label(format!("{fps:.0} fps"));
            }
            if let Some(e) = error {
                ui.separator();
                ui.colored_label(egui::Color32::from_rgb(200, 40, 30), e);
            }
            if let Some(note) = &self.note {
                ui.separator();
                ui.label(note);
            }
        });
        action
    }
}
