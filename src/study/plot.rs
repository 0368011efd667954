//! The studies' plots as PNG: ζ against f for every parameter set (the
//! paper's "distribution of unstable frequencies", Figs. 7–11, with its
//! published results overlaid where given), and ζ against the last varied
//! key with each tracked mode as a line. Drawn by
//! plotters into an RGB buffer, encoded by `image`, written atomically.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Once;

use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};
use plotters::prelude::*;
use plotters::style::FontStyle;

use super::table::{Row, Table};
use crate::output::write_atomic;
use crate::solver::analysis::band::Band;

const SIZE: (u32, u32) = (1440, 800);
/// Width of the legend panel at the right of the plot, px.
const LEGEND_WIDTH: u32 = 400;
/// The font plotters draws with: the egui font that has μ, ζ and −.
const FONT: &str = "sans-serif";
/// Series with their own colour and legend entry; more are drawn grey.
const MAX_LEGEND: usize = 10;
/// At most this many ζ-against-parameter plots (one per line of the grid).
pub const MAX_LINE_PLOTS: usize = 100;

/// What every plot's labels need besides the table.
#[derive(Clone, Debug)]
pub struct PlotLabels {
    pub scenario: String,
    pub band: Band,
    pub zeta: f64,
}

#[derive(Debug, thiserror::Error)]
#[error("plot {path}: {cause}")]
pub struct PlotError {
    pub path: String,
    pub cause: String,
}

/// Writes `zeta-vs-frequency.png` and, when the last key has several
/// values, the ζ-against-parameter plots; returns the files written.
pub fn plot_all(dir: &Path, table: &Table, labels: &PlotLabels) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    let path = dir.join("zeta-vs-frequency.png");
    zeta_against_frequency(&path, table, labels)?;
    written.push(path);
    let Some(last) = table.keys.len().checked_sub(1) else { return Ok(written) };
    // Lines: rows sharing every varied value but the last.
    let mut lines: BTreeMap<Vec<u64>, Vec<&Row>> = BTreeMap::new();
    for row in &table.rows {
        lines.entry(row.values[..last].iter().map(|v| v.to_bits()).collect()).or_default().push(row);
    }
    let several_steps = |rows: &Vec<&Row>| rows.iter().any(|r| r.values[last] != rows[0].values[last]);
    let lines: Vec<Vec<&Row>> = lines.into_values().filter(several_steps).collect();
    let key = &table.keys[last];
    for (i, rows) in lines.iter().take(MAX_LINE_PLOTS).enumerate() {
        let name =
            if lines.len() == 1 { format!("zeta-vs-{key}.png") } else { format!("zeta-vs-{key}-{:03}.png", i + 1) };
        let path = dir.join(name);
        let fixed: Vec<String> =
            table.keys[..last].iter().zip(&rows[0].values).map(|(k, v)| format!("{k} = {}", number(*v))).collect();
        zeta_against_parameter(&path, key, rows, &fixed.join(", "), labels)?;
        written.push(path);
    }
    Ok(written)
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a font egui ships and draws with: they parse.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    });
}

/// A colour along a blue → green → orange ramp, t ∈ [0, 1] (readable on
/// white and in grey print).
fn ramp(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 4] = [(49, 54, 149), (33, 145, 140), (120, 190, 60), (230, 120, 20)];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let (i, f) = ((x.floor() as usize).min(STOPS.len() - 2), x - x.floor().min((STOPS.len() - 2) as f64));
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Axis label with the unit of a scenario key.
pub fn axis_label(key: &str) -> String {
    let unit = match key {
        "friction.mu" | "friction.velocity.mu_static" | "friction.velocity.mu_kinetic" => "–",
        "friction.velocity.decay" => "s/m",
        "vehicle.speed_kmh" => "km/h",
        "material.youngs_modulus" => "Pa",
        "material.density" => "kg/m³",
        "material.poisson_ratio" | "track.rail_cant" => "–",
        "mesh.wheel_circumferential_divisions" => "divisions",
        "analysis.cutoff_hz" => "Hz",
        k if k.ends_with("_deg") => "°",
        k if k.starts_with("sleeper.c_") || k.starts_with("suspension.c_") => "N s/m",
        k if k.starts_with("sleeper.k_") || k.starts_with("suspension.k_") => "N/m",
        k if k.starts_with("suspension.force_") => "N",
        k if k.starts_with("track.") || k.starts_with("mesh.") || k == "suspension.journal_span" => "m",
        _ => return key.to_string(),
    };
    format!("{key} [{unit}]")
}

/// y range: all of the unstable side and the threshold; the stable side up
/// to twice the deepest instability (a heavily damped mode would otherwise
/// squash the region that matters).
fn zeta_range<'a>(zetas: impl Iterator<Item = &'a f64> + Clone, zeta: f64) -> (f64, f64) {
    let lo = zetas.clone().copied().fold(2.0 * zeta, f64::min);
    let hi = zetas.copied().fold(-2.0 * zeta, f64::max).min(2.0 * lo.abs());
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

/// How a legend entry is drawn.
#[derive(Clone, Copy)]
enum Mark {
    Dot,
    Line,
    Dashed,
    /// A published mode.
    Cross,
    /// A published frequency.
    Vertical,
    /// A published ζ.
    Dotted,
}

/// The legend entries of a plot, drawn in their own panel so they hide no
/// data.
type Legend = Vec<(String, RGBColor, Mark)>;

fn draw_legend(area: &DrawingArea<BitMapBackend, plotters::coord::Shift>, entries: &Legend) -> Result<(), String> {
    let fault = |e: &dyn std::fmt::Display| e.to_string();
    let (left, top, line) = (12, 70, 26);
    for (i, (text, colour, mark)) in entries.iter().enumerate() {
        let y = top + i as i32 * line;
        let style = colour.stroke_width(3);
        match mark {
            Mark::Dot => area.draw(&Circle::new((left + 14, y), 5, colour.filled())),
            Mark::Line => area.draw(&PathElement::new(vec![(left, y), (left + 28, y)], style)),
            Mark::Dashed => area
                .draw(&PathElement::new(vec![(left, y), (left + 10, y)], style))
                .and_then(|_| area.draw(&PathElement::new(vec![(left + 16, y), (left + 28, y)], style))),
            Mark::Cross => area.draw(&Cross::new((left + 14, y), 7, colour.stroke_width(3))),
            Mark::Vertical => area
                .draw(&PathElement::new(vec![(left + 14, y - 10), (left + 14, y - 3)], colour.stroke_width(2)))
                .and_then(|_| {
                    area.draw(&PathElement::new(vec![(left + 14, y + 3), (left + 14, y + 10)], colour.stroke_width(2)))
                }),
            Mark::Dotted => (0..4).try_for_each(|k| {
                let x = left + 7 * k;
                area.draw(&PathElement::new(vec![(x, y), (x + 4, y)], colour.stroke_width(2)))
            }),
        }
        .map_err(|e| fault(&e))?;
        area.draw(&Text::new(text.clone(), (left + 38, y - 9), (FONT, 17).into_font())).map_err(|e| fault(&e))?;
    }
    Ok(())
}

fn encode(path: &Path, draw: impl FnOnce(&mut [u8]) -> Result<(), String>) -> Result<(), PlotError> {
    register_font();
    let error = |cause: String| PlotError { path: path.display().to_string(), cause };
    let mut pixels = vec![255u8; (SIZE.0 * SIZE.1 * 3) as usize];
    draw(&mut pixels).map_err(error)?;
    let mut png = Vec::new();
    PngEncoder::new(&mut png)
        .write_image(&pixels, SIZE.0, SIZE.1, ExtendedColorType::Rgb8)
        .map_err(|e| error(e.to_string()))?;
    write_atomic(path, |w| std::io::Write::write_all(w, &png)).map_err(|e| error(e.cause))
}

/// One parameter set of a distribution plot: its label and the (f in Hz, ζ)
/// of its modes in the band.
#[derive(Clone, Debug)]
pub struct ModeSet {
    pub label: String,
    pub modes: Vec<(f64, f64)>,
}

/// A published result drawn over ours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Published {
    /// A mode with its frequency (Hz) and ζ: a cross.
    Mode { frequency_hz: f64, zeta: f64 },
    /// A frequency given without its ζ: a vertical dotted line.
    Frequency(f64),
    /// A ζ given without its frequency: a horizontal dotted line.
    Zeta(f64),
}

/// The paper's "distribution of unstable frequencies": ζ against f of every
/// mode of each set, published results overlaid.
#[derive(Clone, Debug)]
pub struct Distribution {
    /// The title; name the scenario in it.
    pub title: String,
    pub sets: Vec<ModeSet>,
    /// Published results, one legend entry and colour per group (black,
    /// then purple, then brown).
    pub published: Vec<(String, Vec<Published>)>,
}

/// Writes a distribution plot: the band is the x axis, `labels.zeta` the
/// dashed threshold, modes below it drawn larger.
pub fn distribution(path: &Path, plot: &Distribution, labels: &PlotLabels) -> Result<(), PlotError> {
    let published_zetas: Vec<f64> = plot
        .published
        .iter()
        .flat_map(|(_, marks)| marks)
        .filter_map(|m| match *m {
            Published::Mode { zeta, .. } | Published::Zeta(zeta) => Some(zeta),
            Published::Frequency(_) => None,
        })
        .collect();
    let zetas: Vec<f64> = plot.sets.iter().flat_map(|s| s.modes.iter().map(|m| m.1)).chain(published_zetas).collect();
    let (y0, y1) = zeta_range(zetas.iter(), labels.zeta);
    let (x0, x1) = (labels.band.low(), labels.band.high());
    encode(path, |pixels| {
        let fault = |e: &dyn std::fmt::Display| e.to_string();
        let root = BitMapBackend::with_buffer(pixels, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fault(&e))?;
        let (area, panel) = root.split_horizontally(SIZE.0 - LEGEND_WIDTH);
        let mut chart = axes(&area, &plot.title, (x0, x1), (y0, y1))?;
        chart
            .configure_mesh()
            .x_desc(format!("frequency f [Hz] (band {x0}–{x1} Hz)"))
            .y_desc("effective damping ratio ζ [–]")
            .label_style((FONT, 17))
            .axis_desc_style((FONT, 20))
            .draw()
            .map_err(|e| fault(&e))?;
        let mut legend = vec![threshold_line(&mut chart, (x0, x1), labels.zeta)?];
        let n = plot.sets.len();
        // Heavily damped modes above the range are left out and counted
        // (drawn at the edge they would read as ζ = the edge).
        let mut above = 0;
        for (i, set) in plot.sets.iter().enumerate() {
            let colour = ramp(if n > 1 { i as f64 / (n - 1) as f64 } else { 0.0 });
            above += set.modes.iter().filter(|m| m.1 > y1).count();
            chart
                .draw_series(set.modes.iter().filter(|m| m.1 <= y1).map(|&(f, zeta)| {
                    let size = if zeta < labels.zeta { 5 } else { 3 };
                    Circle::new((f, zeta), size, colour.filled())
                }))
                .map_err(|e| fault(&e))?;
            // Every set in the legend when few; else the first and the last,
            // the colour ramp running between them.
            if n <= MAX_LEGEND || i == 0 || i == n - 1 {
                legend.push((set.label.clone(), colour, Mark::Dot));
                if n > MAX_LEGEND && i == 0 {
                    legend.push((format!("… {} sets between, colour ramping", n - 2), colour, Mark::Line));
                }
            }
        }
        legend.push(("(larger dots: unstable)".into(), BLACK, Mark::Dot));
        if above > 0 {
            legend.push((format!("({above} modes above ζ = {y1:.3} not shown)"), WHITE, Mark::Dot));
        }
        // Published groups in black, purple, brown.
        const INKS: [RGBColor; 3] = [RGBColor(20, 20, 20), RGBColor(130, 40, 150), RGBColor(150, 90, 20)];
        for (g, (label, marks)) in plot.published.iter().enumerate() {
            let ink = INKS[g % INKS.len()];
            for mark in marks {
                let line = match *mark {
                    Published::Mode { frequency_hz, zeta } => {
                        let cross = Cross::new((frequency_hz, zeta), 9, ink.stroke_width(3));
                        chart.draw_series(std::iter::once(cross)).map_err(|e| fault(&e))?;
                        continue;
                    }
                    Published::Frequency(f) => vec![(f, y0), (f, y1)],
                    Published::Zeta(zeta) => vec![(x0, zeta), (x1, zeta)],
                };
                chart.draw_series(DashedLineSeries::new(line, 4, 5, ink.stroke_width(2))).map_err(|e| fault(&e))?;
            }
            let mark = match marks.first() {
                Some(Published::Mode { .. }) => Mark::Cross,
                Some(Published::Frequency(_)) => Mark::Vertical,
                _ => Mark::Dotted,
            };
            legend.push((label.clone(), ink, mark));
        }
        draw_legend(&panel, &legend)?;
        root.present().map_err(|e| fault(&e))
    })
}

/// The sweep's distribution plot: every parameter set of the table.
fn zeta_against_frequency(path: &Path, table: &Table, labels: &PlotLabels) -> Result<(), PlotError> {
    // The parameter sets in table order.
    let mut sets: Vec<(usize, ModeSet)> = Vec::new();
    for row in &table.rows {
        let mode = (row.eigenvalue.frequency_hz, row.eigenvalue.damping_ratio);
        match sets.last_mut() {
            Some((c, set)) if *c == row.combination => set.modes.push(mode),
            _ => sets.push((row.combination, ModeSet { label: set_label(&table.keys, row), modes: vec![mode] })),
        }
    }
    let title = format!("{}: ζ against frequency, {} parameter sets", labels.scenario, sets.len());
    let plot = Distribution { title, sets: sets.into_iter().map(|(_, s)| s).collect(), published: Vec::new() };
    distribution(path, &plot, labels)
}

fn zeta_against_parameter(
    path: &Path,
    key: &str,
    rows: &[&Row],
    fixed: &str,
    labels: &PlotLabels,
) -> Result<(), PlotError> {
    let last = rows[0].values.len() - 1;
    let x = |r: &Row| r.values[last];
    let (x0, x1) = rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| (lo.min(x(r)), hi.max(x(r))));
    let pad = if x1 > x0 { 0.02 * (x1 - x0) } else { 0.5 };
    let (y0, y1) = zeta_range(rows.iter().map(|r| &r.eigenvalue.damping_ratio), labels.zeta);
    // Branches by id, each ordered along the parameter; the most unstable
    // ones get a colour and a legend entry.
    let mut branches: BTreeMap<usize, Vec<&Row>> = BTreeMap::new();
    for r in rows {
        branches.entry(r.mode_id.unwrap_or(usize::MAX)).or_default().push(r);
    }
    let deepest = |b: &[&Row]| -> (f64, f64) {
        b.iter()
            .map(|r| (r.eigenvalue.damping_ratio, r.eigenvalue.frequency_hz))
            .fold((f64::INFINITY, f64::NAN), |m, p| if p.0 < m.0 { p } else { m })
    };
    let mut ranked: Vec<Vec<&Row>> = branches.into_values().collect();
    ranked.sort_by(|a, b| deepest(a).0.total_cmp(&deepest(b).0));
    let coloured = ranked.iter().take(MAX_LEGEND).filter(|b| deepest(b).0 < labels.zeta).count();
    let mut title = format!("{}: ζ of the tracked modes against {key}", labels.scenario);
    if !fixed.is_empty() {
        title = format!("{title} ({fixed})");
    }
    encode(path, |pixels| {
        let fault = |e: &dyn std::fmt::Display| e.to_string();
        let root = BitMapBackend::with_buffer(pixels, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fault(&e))?;
        let (plot, panel) = root.split_horizontally(SIZE.0 - LEGEND_WIDTH);
        let mut chart = axes(&plot, &title, (x0 - pad, x1 + pad), (y0, y1))?;
        chart
            .configure_mesh()
            .x_desc(axis_label(key))
            .y_desc(format!("effective damping ratio ζ [–], modes in {}–{} Hz", labels.band.low(), labels.band.high()))
            .label_style((FONT, 17))
            .axis_desc_style((FONT, 20))
            .draw()
            .map_err(|e| fault(&e))?;
        // Grey first, so the coloured branches are drawn over them.
        let grey = RGBColor(190, 190, 190);
        for branch in ranked.iter().skip(coloured) {
            let points = branch.iter().map(|r| (x(r), r.eigenvalue.damping_ratio));
            chart.draw_series(LineSeries::new(points, grey.stroke_width(1))).map_err(|e| fault(&e))?;
        }
        let mut legend = vec![threshold_line(&mut chart, (x0 - pad, x1 + pad), labels.zeta)?];
        legend.push((format!("other modes ({})", ranked.len() - coloured), grey, Mark::Line));
        for (i, branch) in ranked.iter().take(coloured).enumerate() {
            let colour = ramp(if coloured > 1 { i as f64 / (coloured - 1) as f64 } else { 0.0 });
            let points: Vec<(f64, f64)> = branch.iter().map(|r| (x(r), r.eigenvalue.damping_ratio)).collect();
            chart.draw_series(LineSeries::new(points.clone(), colour.stroke_width(2))).map_err(|e| fault(&e))?;
            chart.draw_series(points.into_iter().map(|p| Circle::new(p, 3, colour.filled()))).map_err(|e| fault(&e))?;
            let (zeta, f) = deepest(branch);
            legend.push((format!("{f:.1} Hz at its least ζ = {zeta:.4}"), colour, Mark::Line));
        }
        draw_legend(&panel, &legend)?;
        root.present().map_err(|e| fault(&e))
    })
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn axes<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<Chart<'a, 'b>, String> {
    ChartBuilder::on(area)
        .caption(title, (FONT, 24))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())
}

/// The instability threshold as a dashed red line across the plot, and its
/// legend entry.
fn threshold_line(chart: &mut Chart, (x0, x1): (f64, f64), zeta: f64) -> Result<(String, RGBColor, Mark), String> {
    let red = RGBColor(200, 30, 30);
    chart
        .draw_series(DashedLineSeries::new(vec![(x0, zeta), (x1, zeta)], 10, 6, red.stroke_width(2)))
        .map_err(|e| e.to_string())?;
    Ok((format!("ζ = {zeta} (unstable below)"), red, Mark::Dashed))
}

fn set_label(keys: &[String], row: &Row) -> String {
    let pairs: Vec<String> = keys.iter().zip(&row.values).map(|(k, v)| format!("{k} = {}", number(*v))).collect();
    pairs.join(", ")
}

/// A value for a label: exponent form when large or small (4e7, not
/// 40000000).
fn number(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e5).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
