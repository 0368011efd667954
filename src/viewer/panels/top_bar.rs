//! The top bar: the scenario picker and file, reset, the presentation and
//! teaching switches, and the exports with their folder.

use std::path::{Path, PathBuf};

use eframe::egui;

use crate::solver::scenario::Scenario;
use crate::viewer::action::Action;
use crate::viewer::file_dialog::{FileDialogs, Pick};
use crate::viewer::session::SessionAction;
use crate::viewer::wake;

pub struct TopBar {
    /// The scenario file as typed or picked; the loaded one after an open.
    open_path: String,
    export_dir: String,
    /// The scenarios shipped in `assets/`, for the picker.
    scenario_files: Vec<PathBuf>,
    dialogs: FileDialogs,
}

impl TopBar {
    /// The bar for the scenario loaded from `path`.
    pub fn new(path: &str) -> TopBar {
        TopBar {
            open_path: path.to_string(),
            export_dir: "railmodes-export".into(),
            scenario_files: scenario_files(Path::new("assets")),
            dialogs: FileDialogs::default(),
        }
    }

    /// The scenario from `path` was loaded.
    pub fn opened(&mut self, path: String) {
        self.open_path = path;
    }

    /// `presentation` and `teaching` are the switches' states.
    pub fn ui(&mut self, ui: &mut egui::Ui, presentation: bool, teaching: bool) -> Vec<Action> {
        let mut actions = Vec::new();
        ui.horizontal_wrapped(|ui| {
            ui.label("Scenario:");
            egui::ComboBox::from_id_salt("scenario").selected_text(&self.open_path).show_ui(ui, |ui| {
                for f in &self.scenario_files {
                    let name = f.display().to_string();
                    if ui.selectable_label(name == self.open_path, &name).clicked() {
                        actions.push(Action::Open(name));
                    }
                }
            });
            let edit = ui.add(egui::TextEdit::singleline(&mut self.open_path).desired_width(180.0));
            if ui.button("Open").clicked() || (edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter))) {
                actions.push(Action::Open(self.open_path.clone()));
            }
            if ui.add_enabled(!self.dialogs.is_open(), egui::Button::new("Browse…")).clicked() {
                let start = Path::new(&self.open_path).parent().filter(|p| p.is_dir()).unwrap_or(Path::new("."));
                self.dialogs.open(Pick::Scenario, start, wake(ui.ctx()));
            }
            if ui.button("Reset to scenario").clicked() {
                actions.push(SessionAction::ResetToScenario.into());
            }
            ui.separator();
            if ui.selectable_label(presentation, "Presentation (F11)").clicked() {
                actions.push(Action::TogglePresentation);
            }
            if ui.selectable_label(teaching, "Teaching: 2-DOF model").clicked() {
                actions.push(Action::ToggleTeaching);
            }
            if ui
                .button("Teaching preset")
                .on_hover_text("presentation mode, the 2-DOF model below the full one")
                .clicked()
            {
                actions.push(Action::TeachingPreset);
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
            let dir = PathBuf::from(&self.export_dir);
            if ui.button("PNG view").clicked() {
                actions.push(Action::ExportPng(dir.clone()));
            }
            if ui.button("GIF mode").clicked() {
                actions.push(Action::ExportGif(dir.clone()));
            }
            if ui.button("CSV table").clicked() {
                actions.push(Action::ExportCsv(dir));
            }
        });
        actions
    }

    /// Takes the answer of a file dialog once the user has given it: a
    /// scenario to open, or the export folder (kept here).
    pub fn take_dialog_answer(&mut self) -> Option<Action> {
        match self.dialogs.answer()? {
            (Pick::Scenario, Some(path)) => Some(Action::Open(path.display().to_string())),
            (Pick::ExportFolder, Some(path)) => {
                self.export_dir = path.display().to_string();
                None
            }
            (_, None) => Some(Action::Note(
                "no file chosen (the dialog needs xdg-desktop-portal or zenity; a path can be typed)".into(),
            )),
        }
    }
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
