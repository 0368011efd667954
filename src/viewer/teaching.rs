//! The teaching preset: the two-degree-of-freedom friction model of
//! [`crate::solver::two_dof`], its two frequencies merging into a pair of
//! modes, one growing and one decaying, as μ passes μ_c, next to the full
//! model's current μ.

use eframe::egui;
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};

use crate::solver::two_dof::TwoDofModel;

/// Draws f and Re λ of the model against μ, with μ_c and the viewer's μ.
pub fn ui(ui: &mut egui::Ui, mu: f64) {
    let model = TwoDofModel::CLASSROOM;
    let mu_c = model.flutter_threshold();
    let top = (2.0 * mu_c).max(mu * 1.2).min(2.0);
    let steps = 400;
    let mus: Vec<f64> = (0..=steps).map(|k| top * k as f64 / steps as f64).collect();
    // The two eigenvalues with Im λ > 0, ordered by frequency.
    let upper = |mu: f64| {
        let mut l: Vec<_> = model.eigenvalues(mu).into_iter().filter(|l| l.im > 0.0).collect();
        l.sort_by(|a, b| a.im.total_cmp(&b.im));
        l
    };
    let curve = |k: usize, part: fn(faer::c64) -> f64| -> PlotPoints {
        mus.iter().filter_map(|&m| upper(m).get(k).map(|&l| [m, part(l)])).collect()
    };
    ui.label(format!(
        "Wheel (m_w = {} kg) tied to a rail (m_r = {} kg) through the normal contact; friction μN acts along the track. \
         Below μ_c = {mu_c:.3} the two modes are neutral; at μ_c their frequencies merge and one mode grows (Re λ > 0): \
         friction-induced self-excited vibration, the mechanism the full model finds at the wheel–rail contacts.",
        model.mw, model.mr
    ));
    ui.columns(2, |cols| {
        Plot::new("two-dof frequency").height(220.0).x_axis_label("μ").y_axis_label("f [Hz]").legend(Legend::default()).show(
            &mut cols[0],
            |p| {
                p.line(Line::new("mode 1", curve(0, |l| l.im / std::f64::consts::TAU)));
                p.line(Line::new("mode 2", curve(1, |l| l.im / std::f64::consts::TAU)));
                p.vline(VLine::new(format!("μ_c = {mu_c:.3}"), mu_c));
                p.vline(VLine::new(format!("viewer μ = {mu:.3}"), mu).color(egui::Color32::from_rgb(230, 120, 0)));
            },
        );
        Plot::new("two-dof growth").height(220.0).x_axis_label("μ").y_axis_label("Re λ [1/s]").legend(Legend::default()).show(
            &mut cols[1],
            |p| {
                p.line(Line::new("mode 1", curve(0, |l| l.re)));
                p.line(Line::new("mode 2", curve(1, |l| l.re)));
                p.vline(VLine::new(format!("μ_c = {mu_c:.3}"), mu_c));
                p.vline(VLine::new(format!("viewer μ = {mu:.3}"), mu).color(egui::Color32::from_rgb(230, 120, 0)));
            },
        );
    });
}
