//! The report's markdown and plots: the sections as the studies write them,
//! and the tables every study shares.

use std::fmt::Write as _;
use std::path::Path;

use super::{PaperError, BAND, UNSTABLE};
use crate::solver::analysis::stability::{BandEigenvalues, ComplexEigenvalue, OutsideBand};
use crate::solver::analysis::ComplexSolution;
use crate::study::plot::{distribution, Distribution, ModeSet, PlotLabels, Published};

/// One parameter set of a study: its label, our modes in the band (most
/// unstable first), and what the band left out.
pub struct Case {
    pub label: String,
    pub eigenvalues: Vec<ComplexEigenvalue>,
    pub outside: OutsideBand,
}

impl Case {
    pub fn new(label: impl Into<String>, found: BandEigenvalues) -> Case {
        Case { label: label.into(), eigenvalues: found.in_band, outside: found.outside }
    }

    pub fn of_solution(label: impl Into<String>, solution: &ComplexSolution) -> Case {
        Case { label: label.into(), eigenvalues: solution.eigenvalues.clone(), outside: solution.outside }
    }

    pub fn unstable(&self) -> impl Iterator<Item = &ComplexEigenvalue> {
        self.eigenvalues.iter().filter(|e| e.damping_ratio < UNSTABLE)
    }

    /// The most unstable mode in the band.
    pub fn worst(&self) -> Option<&ComplexEigenvalue> {
        self.eigenvalues.first()
    }

    /// "ζ (f)" of the most unstable mode, or "–".
    pub fn worst_text(&self) -> String {
        self.worst().map_or("–".into(), |e| format!("{:.4} ({:.2})", e.damping_ratio, e.frequency_hz))
    }
}

/// What every study writes to: the markdown and the plot directory.
pub struct Report<'a> {
    /// The section being written.
    md: String,
    /// Finished sections by their place in the report (the studies run
    /// grouped by structure, the report reads in the paper's order).
    sections: Vec<(u32, String)>,
    dir: &'a Path,
}

impl<'a> Report<'a> {
    pub fn new(dir: &'a Path) -> Self {
        Report { md: String::new(), sections: Vec::new(), dir }
    }

    pub fn line(&mut self, text: impl AsRef<str>) {
        let _ = writeln!(self.md, "{}", text.as_ref());
    }

    /// Files the section being written at `place`.
    pub fn finish(&mut self, place: u32) {
        let md = std::mem::take(&mut self.md);
        self.sections.push((place, md));
    }

    /// The sections in their places.
    pub fn into_markdown(mut self) -> String {
        self.sections.sort_by_key(|(place, _)| *place);
        self.sections.into_iter().map(|(_, md)| md).collect()
    }

    /// The distribution plot of `cases` with the published results, and its
    /// image link.
    pub fn plot(
        &mut self,
        file: &str,
        title: &str,
        cases: &[Case],
        published: Vec<(String, Vec<Published>)>,
    ) -> Result<(), PaperError> {
        let sets = cases
            .iter()
            .map(|c| ModeSet {
                label: c.label.clone(),
                modes: c.eigenvalues.iter().map(|e| (e.frequency_hz, e.damping_ratio)).collect(),
            })
            .collect();
        let labels = PlotLabels { scenario: String::new(), band: BAND, zeta: UNSTABLE };
        let plot = Distribution { title: title.to_string(), sets, published };
        distribution(&self.dir.join(file), &plot, &labels)?;
        self.line(format!("![{title}]({file})\n"));
        Ok(())
    }

    /// The published modes with their wavelength at `speed_kmh`.
    pub fn published_table(&mut self, published: &[Published], speed_kmh: f64) {
        self.line(format!(
            "Paper (unstable modes):\n\n| f [Hz] | ζ | wavelength at {speed_kmh} km/h [m] |\n|---|---|---|"
        ));
        for p in published {
            if let Published::Mode { frequency_hz, zeta } = *p {
                self.line(format!("| {frequency_hz:.2} | {zeta} | {:.4} |", speed_kmh / 3.6 / frequency_hz));
            }
        }
        self.line("");
    }

    /// Our unstable modes with where their energy is, and the nearest
    /// published frequency; then what the band left out.
    pub fn modes_table(&mut self, ours: &ComplexSolution, published: &[Published]) {
        self.line(format!(
            "railmodes ({} unstable of {} modes in the band; projected on {} normal modes):\n",
            ours.modes.len(),
            ours.eigenvalues.len(),
            ours.projected_on
        ));
        self.line("| f [Hz] | ζ | wavelength [m] | high rail | low rail | wheelset | nearest published f |\n|---|---|---|---|---|---|---|");
        let frequencies: Vec<f64> = published
            .iter()
            .filter_map(|p| if let Published::Mode { frequency_hz, .. } = p { Some(*frequency_hz) } else { None })
            .collect();
        for m in &ours.modes {
            let e = &m.eigenvalue;
            let nearest =
                frequencies.iter().min_by(|a, b| (*a - e.frequency_hz).abs().total_cmp(&(*b - e.frequency_hz).abs()));
            self.line(format!(
                "| {:.2} | {:.4} | {:.4} | {:.0} % | {:.0} % | {:.0} % | {} |",
                e.frequency_hz,
                e.damping_ratio,
                e.wavelength,
                100.0 * m.location.high_rail,
                100.0 * m.location.low_rail,
                100.0 * m.location.wheelset,
                nearest.map(|f| format!("{f:.2}")).unwrap_or_default()
            ));
        }
        self.line(format!("\n{}.\n", ours.outside.summary(ours.band)));
    }

    /// One row per case: how many unstable, the most negative ζ, every
    /// unstable mode, and the growing roots outside the band.
    pub fn cases_table(&mut self, column: &str, cases: &[Case]) {
        self.line(format!(
            "| {column} | unstable modes | most negative ζ (at f [Hz]) | unstable modes (f Hz / ζ) | outside the band: growing (largest Re λ [1/s]) |\n|---|---|---|---|---|"
        ));
        for c in cases {
            self.line(format!(
                "| {} | {} | {} | {} | {} |",
                c.label,
                c.unstable().count(),
                c.worst_text(),
                unstable_list(&c.eigenvalues),
                growing(&c.outside)
            ));
        }
        self.line("");
    }
}

/// "f / ζ" of every unstable eigenvalue, or "none".
/// "f / ζ" of the most unstable mode of a case, or a dash.
pub fn worst_text(e: Option<&ComplexEigenvalue>) -> String {
    e.map_or("–".into(), |e| format!("{:.2} / {:.4}", e.frequency_hz, e.damping_ratio))
}

pub fn unstable_list(eigenvalues: &[ComplexEigenvalue]) -> String {
    let list: Vec<String> = eigenvalues
        .iter()
        .filter(|e| e.damping_ratio < UNSTABLE)
        .map(|e| format!("{:.2} / {:.4}", e.frequency_hz, e.damping_ratio))
        .collect();
    if list.is_empty() {
        "none".into()
    } else {
        list.join(", ")
    }
}

/// The growing roots a band left out, in a table cell.
pub fn growing(outside: &OutsideBand) -> String {
    if outside.growing == 0 {
        "none".into()
    } else {
        format!("{} ({} real; {:.3e})", outside.growing, outside.growing_real, outside.largest_growth)
    }
}

/// One published group of marks for a plot's legend.
pub fn published(label: &str, marks: &[Published]) -> Vec<(String, Vec<Published>)> {
    vec![(label.to_string(), marks.to_vec())]
}
