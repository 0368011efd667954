//! The left panel: the scenario's friction and sleeper parameters, the mode
//! cutoff and the band, then the display settings and the camera presets.
//! The widgets edit copies; what changed comes back as actions.

use eframe::egui;

use crate::render::{ColourBy, ViewPreset};
use crate::solver::scenario::RailBeam;
use crate::viewer::action::Action;
use crate::viewer::session::{Session, SessionAction};
use crate::viewer::view3d::{Display, GROWTH_CYCLES};

pub fn ui(ui: &mut egui::Ui, session: &Session, display: &Display) -> Vec<Action> {
    let mut actions = scenario(ui, session);
    ui.separator();
    actions.extend(self::display(ui, display));
    actions
}

/// The solve's parameters: friction and damping re-solve at once, stiffness,
/// cutoff and the rails' beam theory (which redo the normal modes) when the
/// drag ends or the choice is made.
fn scenario(ui: &mut egui::Ui, session: &Session) -> Vec<Action> {
    ui.heading("Parameters");
    let mut resolve = false;
    let mut rebuild = false;
    let mut s = session.edit.clone();
    let mut band = session.band;
    egui::Grid::new("parameters").num_columns(2).show(ui, |ui| {
        let velocity = s.friction.velocity.enabled;
        let label = ui.label("friction μ");
        resolve |=
            ui.add_enabled(!velocity, egui::Slider::new(&mut s.friction.mu, 0.0..=1.0)).labelled_by(label.id).changed();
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
        // The beam theory of the rails: warping stiffens their torsion (new normal modes; the
        // wheelset's reduction is reused).
        ui.label("rails");
        ui.horizontal(|ui| {
            for (beam, name) in [(RailBeam::Vlasov, "Vlasov rails"), (RailBeam::Timoshenko, "Timoshenko rails")] {
                rebuild |= ui.radio_value(&mut s.track.rail_beam, beam, name).changed();
            }
        })
        .response
        .on_hover_text(
            "Vlasov: bending about the shear centre, 36 mm below the centroid, and warping torsion. \
             Timoshenko: shear centre at the centroid, no warping.",
        );
        ui.end_row();
        ui.label("band [Hz]");
        ui.horizontal(|ui| {
            let min = ui.label("min");
            let r = ui.add(egui::DragValue::new(&mut band.0).range(0.0..=5000.0).speed(5.0));
            resolve |= r.labelled_by(min.id).changed();
            let max = ui.label("band max");
            let r = ui.add(egui::DragValue::new(&mut band.1).range(0.0..=5000.0).speed(5.0));
            resolve |= r.labelled_by(max.id).changed();
        });
        ui.end_row();
    });
    let mut actions = Vec::new();
    if s != session.edit {
        actions.push(SessionAction::Edit(Box::new(s)).into());
    }
    if band != session.band {
        actions.push(SessionAction::Band(band).into());
    }
    if resolve || rebuild {
        actions.push(SessionAction::Resolve.into());
    }
    actions
}

/// The animation and what is drawn, and the camera presets.
fn display(ui: &mut egui::Ui, display: &Display) -> Vec<Action> {
    ui.heading("Display");
    let mut d = display.clone();
    ui.horizontal(|ui| {
        if ui.button(if d.playing { "pause" } else { "play" }).clicked() {
            d.playing = !d.playing;
        }
        ui.checkbox(&mut d.ghost, "ghost");
        ui.checkbox(&mut d.growth, "growth e^σt");
    });
    ui.horizontal(|ui| {
        ui.checkbox(&mut d.sleepers, "sleepers");
        ui.checkbox(&mut d.springs, "springs").on_hover_text("the sleeper supports' springs, stretched by the mode");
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
    let mut actions = Vec::new();
    if d != *display {
        actions.push(Action::Display(d));
    }
    ui.horizontal_wrapped(|ui| {
        ui.label("camera");
        for preset in ViewPreset::ALL {
            if ui.button(preset.name()).clicked() {
                actions.push(Action::Camera(preset));
            }
        }
    });
    actions
}
