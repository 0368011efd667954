//! The mode table: every mode of the solution in the band, most unstable
//! first or by frequency; a click on a row shows that mode.

use eframe::egui;

use crate::solver::model::EnergyShares;

use crate::viewer::session::{Session, SessionAction};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SortKey {
    Damping,
    Frequency,
}

/// The order and filter of the rows.
pub struct ModeTable {
    sort: SortKey,
    unstable_only: bool,
}

impl Default for ModeTable {
    fn default() -> Self {
        ModeTable { sort: SortKey::Damping, unstable_only: false }
    }
}

impl ModeTable {
    /// Rows of the table in display order: indices into the eigenvalues.
    pub fn rows(&self, session: &Session) -> Vec<usize> {
        let Some(sol) = session.current() else { return Vec::new() };
        let e = &sol.solution.eigenvalues;
        let mut rows: Vec<usize> =
            (0..e.len()).filter(|&i| !self.unstable_only || e[i].damping_ratio < session.zeta).collect();
        if self.sort == SortKey::Frequency {
            rows.sort_by(|&a, &b| e[a].frequency_hz.total_cmp(&e[b].frequency_hz));
        }
        rows
    }

    /// The mode in the row above (`up`) or below the selected one; the
    /// first row's when the selected mode is not in the table.
    pub fn neighbour(&self, session: &Session, up: bool) -> Option<usize> {
        let rows = self.rows(session);
        let at = session.selected.and_then(|s| rows.iter().position(|&r| r == s));
        let next = match at {
            Some(p) if up => p.saturating_sub(1),
            Some(p) => (p + 1).min(rows.len().saturating_sub(1)),
            None => 0,
        };
        rows.get(next).copied()
    }

    pub fn ui(&mut self, ui: &mut egui::Ui, session: &Session) -> Option<SessionAction> {
        ui.horizontal(|ui| {
            ui.heading("Modes");
            ui.checkbox(&mut self.unstable_only, "unstable only");
            ui.label("sort:");
            ui.selectable_value(&mut self.sort, SortKey::Damping, "ζ");
            ui.selectable_value(&mut self.sort, SortKey::Frequency, "f");
        });
        let rows = self.rows(session);
        let Some(sol) = session.current() else {
            ui.label("no solution yet");
            return None;
        };
        let eigenvalues = &sol.solution.eigenvalues;
        let locations = &sol.solution.locations;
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
                    let unstable = e.damping_ratio < session.zeta;
                    let text = |s: String| {
                        let t = egui::RichText::new(s).monospace();
                        if unstable {
                            t.color(egui::Color32::from_rgb(200, 40, 30))
                        } else {
                            t
                        }
                    };
                    let chosen = session.selected == Some(i);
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
        clicked.map(SessionAction::Select)
    }
}
