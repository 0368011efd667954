//! The static state of the paper's two published curved cases: where the
//! y, z and roll balance of the wheelset close (`StaticProblem::closures`),
//! with F_SL towards the low rail (the scenarios) and towards the high rail,
//! and where the state exists at all.

use super::report::Report;
use super::{sets, File, Inputs, PaperError};
use crate::solver::model::static_problem;
use crate::solver::model::statics::{JournalLoads, StaticContactForces};
use crate::solver::scenario::Scenario;

/// The closure μ and admissible window of one case, both senses of F_SL.
#[derive(Clone, Debug, Default)]
pub struct CaseStatics {
    pub closure: Option<f64>,
    pub flipped_closure: Option<f64>,
    pub window: Option<(f64, f64)>,
    /// At the paper's μ for the case (0.4, 0.21).
    pub at_paper: Option<StaticContactForces>,
}

#[derive(Default)]
pub struct StaticsFacts {
    pub fig5: CaseStatics,
    pub threshold: CaseStatics,
}

/// The paper's threshold angles (Fig. 10a).
pub const THRESHOLD_ANGLES: [(&str, f64); 2] = [("contact.left_deg", 15.28), ("contact.right_deg", 1.69)];

fn case(scenario: &Scenario, flipped: &Scenario, paper_mu: f64) -> Result<CaseStatics, PaperError> {
    let (problem, loads) = (static_problem(scenario)?, JournalLoads::from_scenario(scenario));
    let flipped_loads = JournalLoads::from_scenario(flipped);
    Ok(CaseStatics {
        closure: problem.closures(&loads, 0.0, 1.0).first().copied(),
        flipped_closure: problem.closures(&flipped_loads, 0.0, 1.0).first().copied(),
        window: problem.admissible(&loads, 0.0, 1.0).first().copied(),
        at_paper: problem.solve(paper_mu, &loads).ok(),
    })
}

pub fn study(inputs: &Inputs, r: &mut Report) -> Result<StaticsFacts, PaperError> {
    let damped = inputs.load(File::Damped, &[])?;
    let flip = |s: &Scenario| {
        sets(&[
            ("suspension.force_lateral_left", -s.suspension.force_lateral_left),
            ("suspension.force_lateral_right", -s.suspension.force_lateral_right),
        ])
    };
    let angles = sets(&THRESHOLD_ANGLES);
    let at_angles = inputs.load(File::Damped, &angles)?;
    let flipped = inputs.load(File::Damped, &flip(&damped))?;
    let flipped_angles = inputs.load(File::Damped, &[angles.clone(), flip(&damped)].concat())?;
    let facts =
        StaticsFacts { fig5: case(&damped, &flipped, 0.4)?, threshold: case(&at_angles, &flipped_angles, 0.21)? };

    r.line("## The static state (paper 2.5, 3.3)\n");
    r.line(
        "The wheelset's static step has two unknowns (N_L, N_R) and three equations (ΣF_y, ΣF_z, ΣM_x about the axle \
         centre): the third checks the published data. It closes only at one μ, computed here (`railmodes statics`) \
         with the paper's loads (F_SV 103.2 / 91.8 kN, F_SL 7.64 kN per journal), the model's own contact points and \
         directions, and each sense of F_SL, which the paper does not give.\n",
    );
    r.line("| case | paper's μ | μ closing all three, F_SL towards the low rail (ours) | same, towards the high rail | μ where the state exists (both N > 0) | N_L, N_R at the paper's μ [kN] | roll residual there |\n|---|---|---|---|---|---|---|");
    let show = |x: Option<f64>| x.map_or("none".into(), |m| format!("{m:.3}"));
    for (label, paper, c) in [
        ("Fig. 5 angles δ_L 36.41°, δ_R 1.52°", 0.4, &facts.fig5),
        ("threshold angles δ_L 15.28°, δ_R 1.69° (Fig. 10a)", 0.21, &facts.threshold),
    ] {
        let window = c.window.map_or("none".into(), |(a, b)| format!("{a:.3} … {b:.3}"));
        let (forces, roll) = match &c.at_paper {
            Some(f) => (
                format!("{:.1}, {:.1}", f.normal[0] / 1e3, f.normal[1] / 1e3),
                format!("{:+.1} %", 100.0 * f.roll_residual),
            ),
            None => ("no state".into(), "–".into()),
        };
        r.line(format!(
            "| {label} | {paper} | {} | {} | {window} | {forces} | {roll} |",
            show(c.closure),
            show(c.flipped_closure)
        ));
    }
    r.line(
        "\nBoth published states close near their published μ only with F_SL on the wheelset towards the low rail: the \
         scenarios take that sense (`assets/*.toml`). The roll residual is the moment left over as a fraction of \
         (F_SVL + F_SVR) journal_span/2. Outside the window a wheel lifts off (at low μ the high wheel: only friction \
         holds the flange to the rail), and every solve there is refused: a lift-off is no state to linearise about. \
         With the friction–velocity slope off, N enters no other result below (Figs. 5–11); the slope term α N does.\n",
    );
    r.finish(4);
    Ok(facts)
}
