//! The studies that change the track, each on normal modes of its own: the
//! rail length (the undamped count's dependence on end effects), Fig. 11's
//! sleeper support stiffness, and Fig. 6's straight track as an envelope over
//! the wheelset's position in its sleeper bay (mid-span is mirror-symmetric,
//! where longitudinal friction moves no eigenvalue).

use super::report::{published, worst_text, Case, Report};
use super::{failed, say, sets, File, Inputs, PaperError, BAND, UNSTABLE};
use crate::solver::analysis::cache::AnalysisCache;
use crate::solver::analysis::stability::{ComplexEigenvalue, SolveParameters};
use crate::study::plot::Published;
use crate::study::published::{FIG11C, FIG6};

/// The rail lengths of the envelope, m (the scenarios' is 36).
const RAIL_LENGTHS: [f64; 3] = [30.0, 36.0, 42.0];

/// The wheelset's positions in its sleeper bay for the straight envelope, m
/// from mid-span (0.3: over a sleeper).
const OFFSETS: [f64; 7] = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3];

/// One rail length: the curved case undamped and damped.
pub struct LengthRow {
    pub length: f64,
    pub undamped: Case,
    pub damped: Case,
}

#[derive(Default)]
pub struct TrackFacts {
    pub lengths: Vec<LengthRow>,
    pub fig11: Vec<Case>,
    /// Fig. 11(c): our unstable modes within 5 % of the paper's frequencies.
    pub fig11c_near: usize,
    pub straight: Vec<(f64, Case)>,
    /// The straight track's sleeper spacing: mid-span and half a bay from
    /// it are the mirror positions.
    pub sleeper_spacing: f64,
}

pub fn studies(
    inputs: &Inputs,
    analyses: &mut AnalysisCache,
    r: &mut Report,
    facts: &mut TrackFacts,
    progress: &mut dyn FnMut(&str),
) -> Result<(), PaperError> {
    say!(progress, "rail-length envelope ...");
    for length in RAIL_LENGTHS {
        let extra = sets(&[("track.rail_length", length)]);
        let (curved, damped) = (inputs.load(File::Curved, &extra)?, inputs.load(File::Damped, &extra)?);
        say!(progress, "  {length} m: solving normal modes ...");
        let analysis = analyses.get(&curved)?;
        let case = |p: SolveParameters, label: &str| -> Result<Case, PaperError> {
            let found =
                analysis.stability.band_eigenvalues(&p, BAND).map_err(failed(format!("{length} m, {label}")))?;
            Ok(Case::new(format!("{length} m, {label}"), found))
        };
        facts.lengths.push(LengthRow {
            length,
            undamped: case(SolveParameters::from_scenario(&curved), "no damping")?,
            damped: case(SolveParameters::from_scenario(&damped), "damped")?,
        });
    }
    r.line("## The rail length: end effects with and without damping (μ = 0.4)\n");
    r.line(
        "The paper chose 36 m rails \"for end effects to be negligible\" (2.3). Without damping the rails' standing waves are \
         a dense spectrum that the friction coupling picks from, so the undamped count need not settle; with the sleeper \
         damping it does. Conclusions should rest on what does not depend on the length.\n",
    );
    r.line("| rail length | unstable, no damping | most unstable, no damping (f Hz / ζ) | unstable, damped | most unstable, damped | second, damped |\n|---|---|---|---|---|---|");
    for row in &facts.lengths {
        let second = row.damped.unstable().nth(1);
        r.line(format!(
            "| {} m | {} | {} | {} | {} | {} |",
            row.length,
            row.undamped.unstable().count(),
            worst_text(row.undamped.worst()),
            row.damped.unstable().count(),
            worst_text(row.damped.worst()),
            worst_text(second)
        ));
    }
    r.line("");
    r.finish(15);

    say!(progress, "Fig. 11 ...");
    for (label, extra) in [
        ("k_V 34.5e6, k_L 11.18e6 (Fig. 7)", &[][..]),
        ("(a) k_V 14.4e6, k_L 11.18e6", &[("sleeper.k_v", 14.4e6)][..]),
        ("(b) k_V 48e6, k_L 11.18e6 (caption)", &[("sleeper.k_v", 48e6)][..]),
        ("(b) k_V 40e6, k_L 11.18e6 (text)", &[("sleeper.k_v", 40e6)][..]),
        ("(c) k_V 58.8e6, k_L 29.4e6", &[("sleeper.k_v", 58.8e6), ("sleeper.k_l", 29.4e6)][..]),
    ] {
        let scenario = inputs.load(File::Damped, &sets(extra))?;
        say!(progress, "  {label}: solving normal modes ...");
        let analysis = analyses.get(&scenario)?;
        let found = analysis
            .stability
            .band_eigenvalues(&SolveParameters::from_scenario(&scenario), BAND)
            .map_err(failed(format!("Fig. 11 {label}")))?;
        facts.fig11.push(Case::new(label, found));
    }
    let near = |f: f64| FIG11C.iter().any(|p| matches!(*p, Published::Frequency(g) if (f - g).abs() <= 0.05 * g));
    facts.fig11c_near = facts.fig11.last().map_or(0, |c| c.unstable().filter(|e| near(e.frequency_hz)).count());
    r.line("## Fig. 11: sleeper support stiffness (damped, μ = 0.4)\n");
    r.plot(
        "fig11-stiffness.png",
        "Fig. 11: curved-r300-damped, μ = 0.4, sleeper support stiffness varied",
        &facts.fig11,
        published("paper Fig. 11(c): 506.66, 704.09 Hz (ζ not given)", &FIG11C),
    )?;
    r.cases_table("sleeper supports [N/m]", &facts.fig11);
    r.line(
        "Paper: (a) and (b) have two unstable frequencies each (values not given); (c) has 506.66 and 704.09 Hz. \
         The caption of Fig. 11(b) says k_V 48e6 N/m, the text 40e6 N/m: both are run.\n",
    );
    r.finish(11);

    say!(progress, "Fig. 6 over the sleeper bay ...");
    for offset in OFFSETS {
        let scenario = inputs.load(File::Straight, &sets(&[("track.wheel_offset", offset)]))?;
        facts.sleeper_spacing = scenario.track.sleeper_spacing;
        say!(progress, "  wheel {offset} m from mid-span: solving normal modes ...");
        let analysis = analyses.get(&scenario)?;
        let found = analysis
            .stability
            .band_eigenvalues(&SolveParameters::from_scenario(&scenario), BAND)
            .map_err(failed(format!("Fig. 6, offset {offset} m")))?;
        facts.straight.push((offset, Case::new(format!("{offset} m from mid-span"), found)));
    }
    let cases: Vec<Case> = facts
        .straight
        .iter()
        .map(|(_, c)| Case { label: c.label.clone(), eigenvalues: c.eigenvalues.clone(), outside: c.outside })
        .collect();
    r.line("## Fig. 6: straight track, μ = 0.4, no damping, the wheelset anywhere in its sleeper bay\n");
    r.line(
        "With the wheelset at mid-span (or over a sleeper) the straight model is mirror-symmetric about the contact plane, and \
         longitudinal friction with normals in the y–z plane couples the symmetric modes into the antisymmetric ones but not \
         back: no eigenvalue can move with μ (test `symmetric_straight_track_is_blind_to_friction_and_an_offset_wheel_is_not`). \
         The paper does not say where its wheelset stands, so the result is the envelope over positions across one bay \
         (`track.wheel_offset`).\n",
    );
    r.plot(
        "fig06-straight.png",
        "Fig. 6: straight, μ = 0.4, no damping, wheelset positions across a sleeper bay",
        &cases,
        published("paper Fig. 6 (f, ζ)", &FIG6),
    )?;
    r.published_table(&FIG6, 120.0);
    r.cases_table("wheelset position", &cases);
    let mut envelope: Vec<&ComplexEigenvalue> = cases.iter().flat_map(|c| c.unstable()).collect();
    envelope.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let worst = cases.iter().filter_map(|c| c.worst()).min_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio));
    r.line(format!(
        "Envelope over the bay: most negative ζ {} ; frequencies unstable at some position: {}.\n",
        worst_text(worst),
        if envelope.is_empty() {
            "none".to_string()
        } else {
            envelope.iter().map(|e| format!("{:.1}", e.frequency_hz)).collect::<Vec<_>>().join(", ")
        }
    ));
    r.line(format!(
        "Unstable means ζ < {UNSTABLE}; the paper's 431.50 Hz mode (ζ −0.0007) is above that line itself.\n"
    ));
    r.finish(6);
    Ok(())
}
