//! The plots below the 3D view: the stability map of the solution shown (a
//! click on a point shows that mode) and ζ of every mode against μ from the
//! background sweep.

use eframe::egui;
use egui_plot::{uniform_grid_spacer, GridInput, GridMark, HLine, Legend, Plot, PlotPoints, Points, VLine};

use crate::viewer::session::{Session, SessionAction};

pub fn ui(ui: &mut egui::Ui, session: &Session) -> Option<SessionAction> {
    let sol = session.current()?;
    let eigenvalues = &sol.solution.eigenvalues;
    let (mu, band) = (sol.parameters.mu, sol.solution.band);
    let zeta = session.zeta;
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
            .x_grid_spacer(uniform_grid_spacer(nice_steps))
            .y_grid_spacer(uniform_grid_spacer(nice_steps))
            .x_axis_formatter(tick_label)
            .y_axis_formatter(tick_label)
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
                if let Some(e) = session.selected.and_then(|i| eigenvalues.get(i)) {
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
        match &session.sweep {
            None => {
                cols[1].label("μ sweep: computing in the background…");
            }
            Some(points) => {
                let missing: Vec<&crate::viewer::live::SweepPoint> = points.iter().filter(|p| p.no_state.is_some()).collect();
                match (missing.first(), missing.last()) {
                    (Some(first), Some(last)) => cols[1]
                        .label(format!(
                            "μ sweep: ζ of every mode in the band against μ; no static state at {} of the μ ({} … {}): a wheel lifts off",
                            missing.len(),
                            first.mu,
                            last.mu
                        ))
                        .on_hover_text(first.no_state.clone().unwrap_or_default()),
                    _ => cols[1].label("μ sweep: ζ of every mode in the band against μ"),
                };
                let series: Vec<[f64; 2]> =
                    points.iter().flat_map(|p| p.eigenvalues.iter().map(move |e| [p.mu, e.damping_ratio])).collect();
                Plot::new("mu sweep")
                    .height(height - 24.0)
                    .x_grid_spacer(uniform_grid_spacer(nice_steps))
                    .y_grid_spacer(uniform_grid_spacer(nice_steps))
                    .x_axis_formatter(tick_label)
                    .y_axis_formatter(tick_label)
                    .x_axis_label("μ")
                    .y_axis_label("ζ")
                    .legend(Legend::default())
                    .show(&mut cols[1], |p| {
                        p.points(Points::new("modes", PlotPoints::from(series)).radius(1.5));
                        p.hline(HLine::new(format!("ζ = {zeta}"), zeta).color(egui::Color32::from_rgb(200, 40, 30)));
                        p.vline(VLine::new(format!("μ = {mu:.3}"), mu).color(egui::Color32::from_rgb(230, 120, 0)));
                    });
            }
        }
    });
    pick.map(SessionAction::Select)
}

/// Grid steps of 1, 2 or 5 × 10^k: the finest lines at least egui's minimum
/// spacing apart, the two coarser ones 4× and 10× it, so that one of them
/// is wide enough for tick labels. egui_plot's default steps are powers of
/// ten, which on a short ζ axis (±0.08 in 100 points) label only 0.
fn nice_steps(input: GridInput) -> [f64; 3] {
    let base = input.base_step_size;
    [nice_at_least(base), nice_at_least(4.0 * base), nice_at_least(10.0 * base)]
}

/// A tick's value with the decimals its step needs: 0.05 is "0.05" (egui's
/// default rounds the decimals of log10(step), writing 0.05 as "0.1").
fn tick_label(mark: GridMark, _range: &std::ops::RangeInclusive<f64>) -> String {
    format!("{:.*}", decimals(mark.step_size), mark.value)
}

/// Decimals that show every multiple of `step` exactly (a 1-2-5 step).
fn decimals(step: f64) -> usize {
    (-(step.log10() + 1e-9).floor()).max(0.0) as usize
}

/// The smallest 1, 2 or 5 × 10^k that is at least `x` (> 0).
fn nice_at_least(x: f64) -> f64 {
    let power = 10f64.powf(x.log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * power).find(|&step| step >= x * (1.0 - 1e-12)).unwrap_or(10.0 * power)
}

#[cfg(test)]
mod tests {
    use super::{decimals, nice_at_least};

    #[test]
    fn tick_decimals_show_every_multiple_of_the_step() {
        for (step, places) in [(0.05, 2), (0.1, 1), (0.02, 2), (1.0, 0), (200.0, 0), (0.0005, 4)] {
            assert_eq!(decimals(step), places, "step {step}");
        }
    }

    #[test]
    fn grid_steps_are_one_two_five_decades() {
        for (x, step) in
            [(0.013, 0.02), (0.02, 0.02), (0.021, 0.05), (0.6, 1.0), (7.0, 10.0), (130.0, 200.0), (1e-4, 1e-4)]
        {
            let got = nice_at_least(x);
            assert!((got - step).abs() <= 1e-12 * step, "{x}: {got} != {step}");
        }
    }
}
