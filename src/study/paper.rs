//! The paper's report: every study of its section 3 (Figs. 5–13) rerun with
//! this model, and the markdown that sets our numbers beside the published
//! ones (`DIR/README.md` and a distribution plot per study;
//! docs/paper-comparison/ is `railmodes paper`'s output). Everything is
//! written into a staging directory beside DIR and moved into place at the
//! end, so a failed run leaves the previous report as it was.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::output::{create_dir, write_atomic, StagedDir};
use crate::solver::analysis::band::Band;
use crate::solver::analysis::cache::AnalysisCache;
use crate::solver::analysis::stability::{ComplexEigenvalue, SolveParameters};
use crate::solver::analysis::{Analysis, ComplexSolution, Shapes};
use crate::solver::scenario::Scenario;
use crate::study::plot::{distribution, Distribution, ModeSet, PlotLabels, Published};
use crate::study::published::{FIG10A, FIG10B, FIG11C, FIG5, FIG6, FIG8, FIG9};
use crate::study::threshold::Search;

/// What the report is made from and where it goes.
#[derive(Clone, Debug)]
pub struct PaperOptions {
    /// The report's directory: README.md and the PNG plots (replaced whole).
    pub out: PathBuf,
    /// Directory holding the scenarios curved-r300.toml, curved-r300-damped.toml, straight.toml.
    pub assets: PathBuf,
    /// Overrides of every scenario (e.g. a coarse mesh for a quick check;
    /// the committed report uses none).
    pub overrides: Vec<String>,
}

/// What a finished report cost.
#[derive(Clone, Copy, Debug)]
pub struct PaperReport {
    /// Normal-mode analyses run.
    pub analyses: usize,
    pub seconds: f64,
}

/// Hands a progress line to the caller.
macro_rules! say {
    ($progress:expr, $($arg:tt)*) => {
        ($progress)(&format!($($arg)*))
    };
}

const BAND: Band = Band::PAPER;
const UNSTABLE: f64 = -0.001;

/// One parameter set of a study: its label and our modes in the band, most
/// unstable first.
struct Case {
    label: String,
    eigenvalues: Vec<ComplexEigenvalue>,
}

impl Case {
    fn unstable(&self) -> impl Iterator<Item = &ComplexEigenvalue> {
        self.eigenvalues.iter().filter(|e| e.damping_ratio < UNSTABLE)
    }
}

/// What every study writes to: the markdown and the plot directory.
struct Report<'a> {
    /// The section being written.
    md: String,
    /// Finished sections by their place in the report (figure order; the
    /// studies run grouped by structure).
    sections: Vec<(u32, String)>,
    dir: &'a Path,
}

impl Report<'_> {
    fn line(&mut self, text: impl AsRef<str>) {
        let _ = writeln!(self.md, "{}", text.as_ref());
    }

    /// Files the section being written at `place`.
    fn finish(&mut self, place: u32) {
        let md = std::mem::take(&mut self.md);
        self.sections.push((place, md));
    }

    /// The distribution plot of `cases` with the published results, and its
    /// image link.
    fn plot(
        &mut self,
        file: &str,
        title: &str,
        cases: &[Case],
        published: Vec<(String, Vec<Published>)>,
    ) -> Result<(), String> {
        let sets = cases
            .iter()
            .map(|c| ModeSet {
                label: c.label.clone(),
                modes: c.eigenvalues.iter().map(|e| (e.frequency_hz, e.damping_ratio)).collect(),
            })
            .collect();
        let labels = PlotLabels { scenario: String::new(), band: BAND, zeta: UNSTABLE };
        let plot = Distribution { title: title.to_string(), sets, published };
        distribution(&self.dir.join(file), &plot, &labels).map_err(|e| e.to_string())?;
        self.line(format!("![{title}]({file})\n"));
        Ok(())
    }

    /// The published modes with their wavelength at `speed_kmh`.
    fn published_table(&mut self, published: &[Published], speed_kmh: f64) {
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
    /// published frequency.
    fn modes_table(&mut self, ours: &ComplexSolution, published: &[Published]) {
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
        self.line("");
    }

    /// One row per case: how many unstable, the most negative ζ, and every
    /// unstable mode.
    fn cases_table(&mut self, column: &str, cases: &[Case]) {
        self.line(format!("| {column} | unstable modes | most negative ζ (at f [Hz]) | unstable modes (f Hz / ζ) |\n|---|---|---|---|"));
        for c in cases {
            let worst = c
                .eigenvalues
                .first()
                .map_or("–".into(), |e| format!("{:.4} ({:.2})", e.damping_ratio, e.frequency_hz));
            self.line(format!(
                "| {} | {} | {worst} | {} |",
                c.label,
                c.unstable().count(),
                unstable_list(&c.eigenvalues)
            ));
        }
        self.line("");
    }
}

/// "f / ζ" of every unstable eigenvalue, or "none".
fn unstable_list(eigenvalues: &[ComplexEigenvalue]) -> String {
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

fn published(label: &str, marks: &[Published]) -> Vec<(String, Vec<Published>)> {
    vec![(label.to_string(), marks.to_vec())]
}

/// The eigenvalues of every parameter set on one analysis, one after the
/// other: each eigensolve already runs on every core (faer's global
/// parallelism for the dense QR, rayon sweeps for the secular equation); in a
/// rayon pool around the dense solves one of the two workers sat idle on the
/// full model.
fn solve_cases(analysis: &Analysis, sets: Vec<(String, SolveParameters)>) -> Result<Vec<Case>, String> {
    sets.into_iter()
        .map(|(label, p)| {
            let eigenvalues = analysis.stability.eigenvalues(&p, BAND).map_err(|e| format!("{label}: {e}"))?;
            Ok(Case { label, eigenvalues })
        })
        .collect()
}

/// Runs every study and writes the report into `args.out`; `progress` gets a
/// line as each study starts.
pub fn write_report(args: &PaperOptions, progress: &mut dyn FnMut(&str)) -> Result<PaperReport, String> {
    let started = Instant::now();
    if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        create_dir(parent).map_err(|e| e.to_string())?;
    }
    let staging = StagedDir::new(&args.out).map_err(|e| e.to_string())?;
    let read = |name: &str| -> Result<(String, String), String> {
        let path = args.assets.join(name);
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("cannot read scenario file {}: {e}", path.display()))?;
        Ok((text, path.display().to_string()))
    };
    let (curved_text, curved_path) = read("curved-r300.toml")?;
    let (damped_text, damped_path) = read("curved-r300-damped.toml")?;
    let (straight_text, straight_path) = read("straight.toml")?;
    let curved_file = (curved_text.as_str(), curved_path.as_str());
    let damped_file = (damped_text.as_str(), damped_path.as_str());
    let straight_file = (straight_text.as_str(), straight_path.as_str());
    // A scenario with the --set overrides, then the study's own.
    let with = |extra: &[&str]| -> Vec<String> {
        args.overrides.iter().cloned().chain(extra.iter().map(|s| s.to_string())).collect()
    };
    let load = |(text, path): (&str, &str), extra: &[&str]| -> Result<Scenario, String> {
        Scenario::from_toml_str(text, path, &with(extra)).map_err(|e| e.to_string())
    };
    // Damping, μ and the friction–velocity slope leave the normal modes
    // alone: every study of the curved track shares one Analysis (the cache
    // tells by the scenarios' structure). One is kept at a time, so the
    // studies run grouped by structure.
    let mut analyses = AnalysisCache::new(1);
    let mut r = Report { md: String::new(), sections: Vec::new(), dir: staging.path() };

    // ---- The curved track: Figs. 5, 7–10, 12–13 on one Analysis.
    let curved_scenario = load(curved_file, &[])?;
    let damped_scenario = load(damped_file, &[])?;
    let speed = curved_scenario.vehicle.speed_kmh;
    let damped = SolveParameters::from_scenario(&damped_scenario);
    say!(progress, "solving normal modes of {} ...", curved_scenario.name);
    let (nominal, fig5_unstable, fig5_high_rail) = {
        let curved = analyses.get(&curved_scenario).map_err(|e| e.to_string())?;
        let undamped = SolveParameters::from_scenario(&curved_scenario);
        let solve = |p: &SolveParameters| curved.solve(p, BAND, Shapes::Unstable(UNSTABLE)).map_err(|e| e.to_string());

        say!(progress, "Fig. 5 ...");
        let fig5 = solve(&undamped)?;
        r.line("## Fig. 5: curved track (R 300 m), μ = 0.4, no damping\n");
        r.plot(
            "fig05-curved-undamped.png",
            &format!("Fig. 5: {}, μ = 0.4, no damping", curved_scenario.name),
            &[Case { label: "railmodes".into(), eigenvalues: fig5.eigenvalues.clone() }],
            published("paper Fig. 5 (f, ζ)", &FIG5),
        )?;
        r.published_table(&FIG5, speed);
        r.modes_table(&fig5, &FIG5);
        r.line("The paper's most unstable mode is at 477.57 Hz, ζ −0.040, on the low rail and the wheel, wavelength 0.0407 m at 70 km/h.\n");
        r.finish(5);

        say!(progress, "Figs. 7-8 ...");
        let fig7 = solve(&damped)?;
        r.line("## Figs. 7–8: curved track with sleeper damping C_V 14 500, C_L 27 300 N s/m, μ = 0.4\n");
        r.plot(
            "fig07-curved-damped.png",
            &format!("Fig. 7: {}, μ = 0.4, C_V 14 500, C_L 27 300 N s/m", damped_scenario.name),
            &[Case { label: "railmodes".into(), eigenvalues: fig7.eigenvalues.clone() }],
            published("paper Figs. 7–8 (f, ζ)", &FIG8),
        )?;
        r.published_table(&FIG8, speed);
        r.modes_table(&fig7, &FIG8);
        r.line(format!(
            "The damping leaves {} of the {} unstable modes of Fig. 5 (the paper: 2 of 5; \"sleeper support damping can greatly reduce propensity of self-excited vibrations\").\n",
            fig7.modes.len(),
            fig5.modes.len()
        ));
        r.finish(7);

        say!(progress, "Fig. 9 ...");
        r.line("## Fig. 9: sleeper damping varied, μ = 0.4\n");
        for (part, key, name, fixed, values) in [
            ("a", "sleeper.c_l", "C_L", "C_V 14 500 N s/m", [0.0, 5454.5, 54545.0, 109090.0]),
            ("b", "sleeper.c_v", "C_V", "C_L 27 300 N s/m", [0.0, 2900.0, 29000.0, 58000.0]),
        ] {
            let mut sets = Vec::new();
            for v in values {
                let s = load(damped_file, &[&format!("{key}={v}")])?;
                sets.push((format!("{name} = {v} N s/m"), SolveParameters::from_scenario(&s)));
            }
            let cases = solve_cases(&curved, sets)?;
            r.line(format!("### Fig. 9({part}): {name} varied, {fixed}\n"));
            r.plot(
                &format!("fig09{part}-{}.png", name.to_lowercase().replace('_', "")),
                &format!("Fig. 9({part}): {}, μ = 0.4, {fixed}, {name} varied", damped_scenario.name),
                &cases,
                published("paper Fig. 9: about 476.7 Hz (ζ not given)", &FIG9),
            )?;
            r.cases_table(name, &cases);
        }
        r.line("Paper: in every case of both series a self-excited vibration at about 476.7 Hz remains; with too little damping more modes go unstable.\n");
        r.finish(9);

        say!(progress, "Fig. 10 and the friction coefficient series ...");
        let mus = [0.21, 0.25, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8];
        let series = |base: &SolveParameters| {
            solve_cases(&curved, mus.iter().map(|&mu| (format!("μ = {mu}"), SolveParameters { mu, ..*base })).collect())
        };
        let (damped_mu, undamped_mu) = (series(&damped)?, series(&undamped)?);
        let ends = || -> Vec<Case> {
            [0, mus.len() - 1]
                .iter()
                .map(|&i| Case { label: damped_mu[i].label.clone(), eigenvalues: damped_mu[i].eigenvalues.clone() })
                .collect()
        };
        let mut marks = published("paper Fig. 10(a), μ 0.21: ζ −0.00064 (f not given)", &FIG10A);
        marks.extend(published("paper Fig. 10(b), μ 0.8: ζ down to −0.082", &FIG10B));
        r.line("## Fig. 10: friction coefficient, damped (C_V 14 500, C_L 27 300 N s/m)\n");
        r.plot(
            "fig10-mu-damped.png",
            &format!("Fig. 10: {}, μ = 0.21 and 0.8 (δ_L 36.41°, δ_R 1.52°)", damped_scenario.name),
            &ends(),
            marks.clone(),
        )?;
        r.cases_table("μ", &ends());
        r.line(
            "The paper's Fig. 10(a) is at its threshold contact angles δ_L 15.28°, δ_R 1.69°. Both cases here are at the Fig. 5 angles; \
             the paper's angles are in the threshold table below.\n\n\
             Paper: no instability below μ = 0.21; at μ 0.21 one mode with ζ −0.00064 (above our threshold ζ −0.001, so it would not count as unstable here); \
             at μ = 0.8, 5 unstable modes with ζ down to −0.082.\n",
        );
        r.line("### The friction coefficient series, damped and undamped\n");
        r.plot(
            "fig10-mu-series-damped.png",
            &format!("μ series: {}, μ = 0.21 … 0.8", damped_scenario.name),
            &damped_mu,
            marks,
        )?;
        r.line("| μ | damped: unstable modes | most negative ζ (at f [Hz]) | undamped: unstable modes | most negative ζ (at f [Hz]) | static step at this μ |\n|---|---|---|---|---|---|");
        let worst = |c: &Case| {
            c.eigenvalues.first().map_or("–".into(), |e| format!("{:.4} ({:.2})", e.damping_ratio, e.frequency_hz))
        };
        for ((mu, d), u) in mus.iter().zip(&damped_mu).zip(&undamped_mu) {
            let statics = curved.model.static_problem.solve(*mu).map_or_else(|e| e.to_string(), |_| "ok".into());
            r.line(format!(
                "| {mu} | {} | {} | {} | {} | {statics} |",
                d.unstable().count(),
                worst(d),
                u.unstable().count(),
                worst(u)
            ));
        }
        r.line(
            "\nWith α = 0 the complex step does not use the normal force, so the rows where the static step fails (the low wheel would lift off) \
             are still computed; they lie outside the linearisation's validity.\n",
        );
        r.finish(10);

        say!(progress, "Figs. 12-13 ...");
        let sloped = load(damped_file, &["friction.velocity.enabled=true"])?;
        let sloped_params = SolveParameters::from_scenario(&sloped);
        let law = &sloped.friction.velocity;
        let cases = solve_cases(
            &curved,
            vec![
                ("slope off (constant μ 0.4)".into(), damped),
                (format!("slope on (dμ/dV = {:.4} s/m)", sloped_params.slope), sloped_params),
            ],
        )?;
        r.line("## Figs. 12–13: friction–velocity slope (damped case)\n");
        r.line(format!(
            "Law μ(V) = μ_k + (μ_s − μ_k) e^(−d_c V) with μ_s {}, μ_k {}, d_c {} s/m (our assumption: the paper gives only μ = 0.4 at V = 0.102 m/s; \
             its Fig. 12 curve is not in the text). At V = ψv = {:.4} m/s: μ = {:.4}, dμ/dV = {:.4} s/m.\n",
            law.mu_static,
            law.mu_kinetic,
            law.decay,
            sloped.sliding_speed(),
            sloped_params.mu,
            sloped_params.slope
        ));
        r.plot(
            "fig13-slope.png",
            &format!("Fig. 13: {}, μ = 0.4, friction–velocity slope off and on", damped_scenario.name),
            &cases,
            Vec::new(),
        )?;
        r.cases_table("slope", &cases);
        r.line(
            "Paper: with the negative slope the negative damping ratios are slightly lower (more unstable); the effect is small (no numbers given).\n\n\
             Ours differs: the slope enters as α N ṡ, a damper of α N per contact. With our assumed law α N is about −0.68 s/m × the static normal force, \
             some −9e4 N s/m at the high rail, a large negative damper beside C_L = 27 300 N s/m. The effect follows from the assumed μ_s, μ_k and d_c, which the paper does not give; \
             they are not tuned.\n",
        );
        r.finish(13);
        let high_rail = fig5.modes.iter().filter(|m| m.location.high_rail > 0.8).count();
        (
            Case { label: "k_V 34.5e6, k_L 11.18e6 (Fig. 7)".into(), eigenvalues: fig7.eigenvalues },
            fig5.modes.len(),
            high_rail,
        )
    };

    // ---- Thresholds: the first two on the curved Analysis still kept.
    say!(progress, "thresholds ...");
    r.line("## Threshold μ_c (bisection in 0 … 0.8, bracket 1e-3)\n");
    r.line(
        "| case | μ_c bracket | complex solves | normal-mode solves | first unstable mode: f, ζ, wavelength | static step |\n|---|---|---|---|---|---|",
    );
    let angles = ["contact.left_deg=15.28", "contact.right_deg=1.69"];
    for (label, file, extra) in [
        ("no damping, δ_L 36.41°, δ_R 1.52° (Fig. 5 case)", curved_file, &[][..]),
        ("damped, δ_L 36.41°, δ_R 1.52° (Fig. 7 case)", damped_file, &[][..]),
        ("damped, δ_L 15.28°, δ_R 1.69° (the paper's threshold case)", damped_file, &angles[..]),
    ] {
        let overrides = with(extra);
        let search = Search::new(file.0, file.1, &overrides, "mu", BAND, UNSTABLE);
        say!(progress, "  {label} ...");
        let row = match search.find((0.0, 0.8), 1e-3, &mut analyses) {
            Ok(found) => {
                let t = &found.threshold;
                // The model was built with the static step at the search's
                // first μ; whether it has a solution at the unstable end and
                // at the paper's μ 0.4:
                let mut statics = |mu: f64| {
                    search
                        .scenario(mu)
                        .map_err(|e| e.to_string())
                        .and_then(|s| analyses.get(&s).map_err(|e| e.to_string()))
                        .and_then(|a| a.model.static_problem.solve(mu).map_err(|e| e.to_string()))
                        .map_or_else(|e| e, |_| "ok".into())
                };
                let statics = format!("at μ_c: {}; at μ 0.4: {}", statics(t.unstable), statics(0.4));
                format!(
                    "{} | {} | {} | {:.2} Hz, ζ {:.5}, {:.4} m | {statics}",
                    t.interval(4),
                    t.solves,
                    found.normal_mode_solves,
                    t.mode.frequency_hz,
                    t.mode.damping_ratio,
                    t.mode.wavelength
                )
            }
            Err(e) => format!("{e} | – | – | – | –"),
        };
        r.line(format!("| {label} | {row} |"));
    }
    r.line(
        "\nPaper: μ_c = 0.21, with one mode at ζ −0.00064 (δ_L 15.28°, δ_R 1.69°, damped). Each search builds its model (if it has none of the same structure) \
         with the static step at its lower end μ = 0, so a case whose static step fails at μ 0.4 is still solved; the last column says whether the static step \
         has a solution at the unstable end of the bracket and at μ 0.4.\n",
    );
    r.finish(11);

    // ---- Fig. 11: stiffer and softer sleeper supports, one Analysis each.
    say!(progress, "Fig. 11 ...");
    let mut fig11 = vec![nominal];
    for (label, sets) in [
        ("(a) k_V 14.4e6, k_L 11.18e6", &["sleeper.k_v=14.4e6"][..]),
        ("(b) k_V 48e6, k_L 11.18e6 (caption)", &["sleeper.k_v=48e6"][..]),
        ("(b) k_V 40e6, k_L 11.18e6 (text)", &["sleeper.k_v=40e6"][..]),
        ("(c) k_V 58.8e6, k_L 29.4e6", &["sleeper.k_v=58.8e6", "sleeper.k_l=29.4e6"][..]),
    ] {
        let scenario = load(damped_file, sets)?;
        say!(progress, "  {label}: solving normal modes ...");
        let analysis = analyses.get(&scenario).map_err(|e| e.to_string())?;
        let eigenvalues = analysis
            .stability
            .eigenvalues(&SolveParameters::from_scenario(&scenario), BAND)
            .map_err(|e| format!("Fig. 11 {label}: {e}"))?;
        fig11.push(Case { label: label.to_string(), eigenvalues });
    }
    r.line("## Fig. 11: sleeper support stiffness (damped, μ = 0.4)\n");
    r.plot(
        "fig11-stiffness.png",
        &format!("Fig. 11: {}, μ = 0.4, sleeper support stiffness varied", damped_scenario.name),
        &fig11,
        published("paper Fig. 11(c): 506.66, 704.09 Hz (ζ not given)", &FIG11C),
    )?;
    r.cases_table("sleeper supports [N/m]", &fig11);
    r.line(
        "Paper: (a) and (b) have two unstable frequencies each (values not given); (c) has 506.66 and 704.09 Hz. \
         The caption of Fig. 11(b) says k_V 48e6 N/m, the text 40e6 N/m: both are run.\n",
    );
    r.finish(12);

    // ---- Fig. 6: the straight track.
    say!(progress, "Fig. 6 ...");
    let straight_scenario = load(straight_file, &[])?;
    say!(progress, "solving normal modes of {} ...", straight_scenario.name);
    let straight = analyses.get(&straight_scenario).map_err(|e| e.to_string())?;
    let fig6 = straight
        .solve(&SolveParameters::from_scenario(&straight_scenario), BAND, Shapes::Unstable(UNSTABLE))
        .map_err(|e| e.to_string())?;
    r.line("## Fig. 6: straight track, μ = 0.4, no damping\n");
    r.plot(
        "fig06-straight.png",
        &format!("Fig. 6: {}, μ = 0.4, no damping", straight_scenario.name),
        &[Case { label: "railmodes".into(), eigenvalues: fig6.eigenvalues.clone() }],
        published("paper Fig. 6 (f, ζ)", &FIG6),
    )?;
    r.published_table(&FIG6, straight_scenario.vehicle.speed_kmh);
    r.modes_table(&fig6, &FIG6);
    r.finish(6);

    let near = |f: f64| FIG11C.iter().any(|p| matches!(*p, Published::Frequency(g) if (f - g).abs() <= 0.05 * g));
    let facts = Facts {
        fig5_unstable,
        fig5_high_rail,
        fig11c_near: fig11.last().map_or(0, |c| c.unstable().filter(|e| near(e.frequency_hz)).count()),
        fig6_unstable: fig6.modes.len(),
    };

    let mut md = String::new();
    let _ = writeln!(md, "# railmodes and the paper's section 3\n");
    let _ = writeln!(
        md,
        "Generated by `railmodes paper --out {}` (do not edit by hand). Band {}–{} Hz, unstable when ζ < {}. \
         Published numbers from `../shared/reference/paper.txt` (section 3) as collected in `reference/facts.md`. \
         Our model is not the paper's ABAQUS mesh (see the README's model description), so numbers differ; \
         nothing here was tuned to agree. Each plot is the paper's \"distribution of unstable frequencies\": ζ of every mode in the band \
         against its frequency, the published results in black.\n",
        args.out.display(),
        BAND.low(),
        BAND.high(),
        UNSTABLE
    );
    if !args.overrides.is_empty() {
        let _ = writeln!(
            md,
            "Every scenario with `--set {}` (not the committed report's settings).\n",
            args.overrides.join(" --set ")
        );
    }
    r.sections.sort_by_key(|(place, _)| *place);
    for (_, section) in &r.sections {
        md.push_str(section);
    }
    md.push_str(&differences(&facts));
    write_atomic(&staging.path().join("README.md"), |f| f.write_all(md.as_bytes())).map_err(|e| e.to_string())?;
    staging.commit().map_err(|e| e.to_string())?;
    Ok(PaperReport { analyses: analyses.runs(), seconds: started.elapsed().as_secs_f64() })
}

/// What the closing section's explanations rest on, read off the studies.
struct Facts {
    /// Fig. 5: unstable modes, and how many of them have most of their
    /// energy (over 80 %) in the high rail.
    fig5_unstable: usize,
    fig5_high_rail: usize,
    /// Fig. 11(c): our unstable modes within 5 % of the paper's frequencies.
    fig11c_near: usize,
    /// Fig. 6: our unstable modes.
    fig6_unstable: usize,
}

/// Why our numbers differ from the paper's, where we can tell.
fn differences(facts: &Facts) -> String {
    let mut md = String::from("## Differences from the paper, and their likely causes\n\n");
    let mut item = |text: String| {
        let _ = writeln!(md, "- {text}");
    };
    item(format!(
        "**Unstable modes without damping (Fig. 5)**: {} where the paper lists 5; {} of them have over 80 % of their kinetic energy in the high rail. \
         Our projection basis adds static-correction vectors of the friction terms (the README: without them the projection finds 8 of the 20 unstable modes \
         of the full model). With them, weakly coupled rail modes go unstable early, which also lowers our μ_c (threshold table) below the paper's 0.21.",
        facts.fig5_unstable, facts.fig5_high_rail
    ));
    item(
        "**The most unstable mode** (the first row of the Fig. 5 table) is, like the paper's 477.57 Hz mode, on the low rail and the wheelset, \
         but at a different frequency; our wheelset and rail meshes are ours (the paper's ABAQUS mesh is not given)."
            .into(),
    );
    item(
        "**The static step** has no solution for the paper's threshold angles at μ 0.4 and, on the Fig. 5 angles, the low wheel lifts off at large μ \
         (the static step columns). Likely cause: our sign and balance of the lateral suspension forces F_SL (\"towards the high rail\", our reading of Fig. 2a); \
         the y–z balance leaves a roll moment, the static step to recheck first. With α = 0 the complex step does not use the normal force, so those cases are still solved."
            .into(),
    );
    item(
        "**The friction–velocity slope (Figs. 12–13)** changes more than the paper's \"small difference\": the law's μ_s, μ_k and d_c are our assumption \
         (the paper gives one point of its Fig. 12 curve), and α N is a large negative damper next to the sleeper damping."
            .into(),
    );
    item(if facts.fig11c_near == 0 {
        "**Stiffer supports (Fig. 11(c))**: we find no unstable mode within 5 % of the paper's 506.66 and 704.09 Hz; our unstable modes stay near those of Fig. 7 \
         (the first row of the Fig. 11 table)."
            .into()
    } else {
        format!("**Stiffer supports (Fig. 11(c))**: {} of our unstable modes lie within 5 % of the paper's 506.66 and 704.09 Hz.", facts.fig11c_near)
    });
    item(if facts.fig6_unstable == 0 {
        "**Straight track (Fig. 6)**: no unstable mode, where the paper has two weak ones (ζ ≥ −0.0022). Likely cause: our braking creep direction on straight track, \
         which is longitudinal, with the symmetric contact at 4.26°."
            .into()
    } else {
        format!(
            "**Straight track (Fig. 6)**: {} unstable modes, the paper two weak ones (ζ ≥ −0.0022).",
            facts.fig6_unstable
        )
    });
    md
}
