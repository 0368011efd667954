//! What the panels and the keyboard ask of the viewer. Panels only read; the
//! changes they want come back as actions, which `ViewerApp::apply` carries
//! out in the order they were asked for, so that the next panel of the same
//! frame already sees them.

use std::path::PathBuf;

use eframe::egui;

use crate::render::ViewPreset;

use super::session::SessionAction;
use super::view3d::Display;

/// One thing asked for, by a widget or a key.
pub enum Action {
    /// A change to the scenario, its solves or the selection.
    Session(SessionAction),
    /// The display settings as the parameters panel left them.
    Display(Display),
    TogglePlay,
    /// Turns the phase θ by this many radians.
    Phase(f64),
    /// Scales the amplitude up or down by a step of ×1.25, within the
    /// slider's range.
    LargerAmplitude,
    SmallerAmplitude,
    Camera(ViewPreset),
    /// Selects the row above or below the selected one in the mode table.
    PreviousMode,
    NextMode,
    TogglePresentation,
    EndPresentation,
    ToggleTeaching,
    /// Presentation mode, the most unstable mode on the whole wheelset and
    /// the two-degree-of-freedom model beside it: one click for a classroom.
    TeachingPreset,
    /// Loads this scenario file in place of the current one.
    Open(String),
    /// A message for the status bar.
    Note(String),
    /// Writes the 3D view as a PNG, one cycle of the mode as a GIF, or the
    /// mode table as CSV into this folder.
    ExportPng(PathBuf),
    ExportGif(PathBuf),
    ExportCsv(PathBuf),
}

impl From<SessionAction> for Action {
    fn from(action: SessionAction) -> Action {
        Action::Session(action)
    }
}

/// The keys' actions: space plays, up/down walk the table, left/right turn
/// the phase, +/- scale the amplitude, F11 and Esc enter and leave
/// presentation mode. None while a text field has the keyboard.
pub fn keys(ctx: &egui::Context) -> Vec<Action> {
    if ctx.egui_wants_keyboard_input() {
        return Vec::new();
    }
    let step = std::f64::consts::TAU / 24.0;
    ctx.input(|i| {
        let pressed = |key| i.key_pressed(key);
        [
            (pressed(egui::Key::Space), Action::TogglePlay),
            (pressed(egui::Key::ArrowUp), Action::PreviousMode),
            (pressed(egui::Key::ArrowDown) && !pressed(egui::Key::ArrowUp), Action::NextMode),
            (pressed(egui::Key::ArrowLeft), Action::Phase(-step)),
            (pressed(egui::Key::ArrowRight), Action::Phase(step)),
            (pressed(egui::Key::Plus) || pressed(egui::Key::Equals), Action::LargerAmplitude),
            (pressed(egui::Key::Minus), Action::SmallerAmplitude),
            (pressed(egui::Key::F11), Action::TogglePresentation),
            (pressed(egui::Key::Escape), Action::EndPresentation),
        ]
        .into_iter()
        .filter_map(|(pressed, action)| pressed.then_some(action))
        .collect()
    })
}
