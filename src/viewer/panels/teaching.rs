//! The teaching panel: the two-degree-of-freedom friction model of
//! [`crate::solver::analysis::two_dof`], its two frequencies merging into a pair of
//! modes, one growing and one decaying, as μ passes μ_c, next to the full
//! model's most negative ζ against μ, stacked beside the 3D view.

use eframe::egui;
use egui_plot::{Corner, HLine, Legend, Line, Plot, PlotPoints, VLine};

use crate::solver::analysis::two_dof::TwoDofModel;
use crate::viewer::session::{Session, SessionAction};

/// What a plot reads off an eigenvalue λ: its frequency or its growth rate.
type EigenvaluePart = fn(faer::c64) -> f64;

const VIEWER_MU: egui::Color32 = egui::Color32::from_rgb(230, 120, 0);

/// The 2-DOF model beside the full model's most negative ζ from the μ
/// sweep; the panel's μ slider drives the full model too.
pub fn ui(ui: &mut egui::Ui, session: &Session) -> Vec<SessionAction> {
    let full: Vec<[f64; 2]> = session
        .sweep
        .iter()
        .flatten()
        .filter_map(|p| p.eigenvalues.iter().map(|e| e.damping_ratio).min_by(f64::total_cmp).map(|z| [p.mu, z]))
        .collect();
    let mut mu = session.edit.friction.mu;
    let editable = !session.edit.friction.velocity.enabled;
    let changed = models(ui, &mut mu, editable, &full, session.zeta);
    let mut actions = Vec::new();
    if mu != session.edit.friction.mu {
        actions.push(SessionAction::Mu(mu));
    }
    if changed {
        actions.push(SessionAction::Resolve);
    }
    actions
}

/// Draws f and Re λ of the 2-DOF model against μ, with μ_c, and the full
/// model's most negative ζ at each μ of `full_model` ([μ, ζ] points, the
/// viewer's μ sweep). A slider edits `mu` when `editable` (the friction–
/// velocity law off); returns whether it changed.
fn models(ui: &mut egui::Ui, mu: &mut f64, editable: bool, full_model: &[[f64; 2]], zeta: f64) -> bool {
    let model = TwoDofModel::CLASSROOM;
    let mu_c = model.flutter_threshold();
    let changed = ui
        .horizontal(|ui| {
            let label = ui.label("friction μ (both models)");
            ui.add_enabled(editable, egui::Slider::new(mu, 0.0..=1.0))
                .labelled_by(label.id)
                .on_disabled_hover_text("the friction–velocity law sets μ")
                .changed()
        })
        .inner;
    let mu = *mu;
    let top = (2.0 * mu_c).max(mu * 1.2).min(2.0);
    let steps = 400;
    let mus: Vec<f64> = (0..=steps).map(|k| top * k as f64 / steps as f64).collect();
    // The two eigenvalues with Im λ > 0, ordered by frequency.
    let upper = |mu: f64| {
        let mut l: Vec<_> = model.eigenvalues(mu).into_iter().filter(|l| l.im > 0.0).collect();
        l.sort_by(|a, b| a.im.total_cmp(&b.im));
        l
    };
    let curve = |k: usize, part: EigenvaluePart| -> PlotPoints {
        mus.iter().filter_map(|&m| upper(m).get(k).map(|&l| [m, part(l)])).collect()
    };
    let full_onset = full_model.iter().find(|p| p[1] < zeta).map(|p| p[0]);
    ui.label(format!(
        "Wheel (m_w = {} kg) tied to a rail (m_r = {} kg) through the normal contact; friction μN acts along the track. \
         Below μ_c = {mu_c:.3} the two modes are neutral; at μ_c their frequencies merge and one mode grows (Re λ > 0): \
         friction-induced self-excited vibration. The full model (bottom plot) {}.",
        model.mw,
        model.mr,
        match (full_model.is_empty(), full_onset) {
            (true, _) => "is still being swept over μ".to_string(),
            (false, Some(m)) => format!("has its first mode with ζ < {zeta} at μ = {m:.2} in the sweep"),
            (false, None) => format!("has no mode with ζ < {zeta} over the sweep"),
        }
    ));
    let marks = |p: &mut egui_plot::PlotUi<'_>| {
        p.vline(VLine::new(format!("2-DOF μ_c = {mu_c:.3}"), mu_c));
        p.vline(VLine::new(format!("viewer μ = {mu:.3}"), mu).color(VIEWER_MU));
    };
    // Three plots stacked in the side panel, sharing its height.
    let height = ((ui.available_height() - 3.0 * ui.spacing().item_spacing.y) / 3.0).max(80.0);
    let plot = |id: &str, y_label: &str, corner| {
        Plot::new(id)
            .height(height)
            .x_axis_label("μ")
            .y_axis_label(y_label)
            .legend(Legend::default().position(corner).text_style(egui::TextStyle::Small))
    };
    let parts: [(&str, &str, Corner, EigenvaluePart); 2] = [
        ("two-dof frequency", "2-DOF f [Hz]", Corner::LeftBottom, |l| l.im / std::f64::consts::TAU),
        ("two-dof growth", "2-DOF Re λ [1/s]", Corner::LeftTop, |l| l.re),
    ];
    for (id, y_label, corner, part) in parts {
        plot(id, y_label, corner).show(ui, |p| {
            for k in 0..2 {
                p.line(Line::new(format!("mode {}", k + 1), curve(k, part)));
            }
            marks(p);
        });
    }
    plot("full model zeta", "full model min ζ", Corner::LeftBottom).show(ui, |p| {
        p.line(
            Line::new("full model", PlotPoints::from(full_model.to_vec())).color(egui::Color32::from_rgb(70, 130, 220)),
        );
        p.hline(HLine::new(format!("ζ = {zeta}"), zeta).color(egui::Color32::from_rgb(200, 40, 30)));
        p.vline(VLine::new(format!("viewer μ = {mu:.3}"), mu).color(VIEWER_MU));
    });
    changed
}
