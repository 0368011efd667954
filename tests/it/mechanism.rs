//! The paper's mechanism on the full curved model, as checks that can fail:
//! no instability without friction, unstable modes in the corrugation band at
//! μ = 0.4, and fewer, weaker ones with the nominal sleeper damping. One set
//! of normal modes serves them all: μ and damping enter only the projected
//! low-rank friction terms and the modal damping. One more test checks the
//! wheelset's Craig–Bampton reduction against the whole tied system.

use std::sync::OnceLock;

use faer::c64;
use railmodes::solver::analysis::band::Band;
use railmodes::solver::analysis::stability::{ComplexEigenvalue, EigenMethod, SolveParameters};
use railmodes::solver::analysis::{Analysis, Shapes};
use railmodes::solver::numerics::qep::quadratic_eigenvalues;
use railmodes::solver::scenario::Scenario;

const UNSTABLE: f64 = -0.001;

fn scenario(name: &str) -> Scenario {
    Scenario::load(&format!("{}/assets/{name}", env!("CARGO_MANIFEST_DIR")), &[]).unwrap()
}

/// The curved model's analysis, built once for the tests that share it.
fn curved() -> &'static Analysis {
    static ANALYSIS: OnceLock<Analysis> = OnceLock::new();
    ANALYSIS.get_or_init(|| Analysis::run(&scenario("curved-r300.toml")).unwrap())
}

#[test]
fn friction_destabilises_the_curved_model_and_sleeper_damping_calms_it() {
    let band = Band::PAPER;
    let analysis = curved();
    let base = SolveParameters::from_scenario(&analysis.model.scenario);
    let solve = |p: SolveParameters| analysis.stability.eigenvalues(&p, band).unwrap();

    let frictionless = solve(SolveParameters { mu: 0.0, ..base });
    let least = frictionless.iter().map(|e| e.damping_ratio).fold(f64::INFINITY, f64::min);
    assert!(least > -1e-6, "unstable without friction: zeta = {least}");

    let unstable = |list: &[ComplexEigenvalue]| -> Vec<(f64, f64)> {
        list.iter().filter(|e| e.damping_ratio < UNSTABLE).map(|e| (e.frequency_hz, e.damping_ratio)).collect()
    };
    let curved = unstable(&solve(SolveParameters { mu: 0.4, ..base }));
    println!("mu = 0.4, no sleeper damping: {curved:?}");
    assert!(curved.iter().any(|&(f, _)| (60.0..=1200.0).contains(&f)), "no unstable mode in 60-1200 Hz");

    // The paper's Fig. 10 trend: the most negative ζ falls as μ grows.
    let mut previous = 0.0;
    for mu in [0.25, 0.4, 0.6, 0.8] {
        let least = solve(SolveParameters { mu, ..base }).iter().map(|e| e.damping_ratio).fold(0.0, f64::min);
        println!("mu = {mu}: most negative zeta {least:.5}");
        assert!(least < previous, "mu = {mu}: {least} not below {previous}");
        previous = least;
    }

    // The damped scenario differs only in its dampers, which enter the
    // projected damping without new normal modes.
    let nominal = railmodes::solver::model::assembly::Dampers::from_scenario(&scenario("curved-r300-damped.toml"));
    let damped = unstable(&solve(SolveParameters { mu: 0.4, damping: nominal, ..base }));
    println!("mu = 0.4, nominal sleeper damping: {damped:?}");
    let worst = |v: &[(f64, f64)]| v.iter().map(|e| e.1).fold(0.0, f64::min);
    assert!(damped.len() < curved.len(), "{} unstable with damping, {} without", damped.len(), curved.len());
    assert!(worst(&damped) > worst(&curved));
}

/// Mode-count convergence of the projection: raising the normal-mode cutoff
/// by 50 % (2400 → 3600 Hz) moves each unstable eigenvalue of the curved
/// case at μ = 0.4 by less than 0.5 % in f and 5e-4 in ζ.
#[test]
fn unstable_eigenvalues_converge_with_the_mode_cutoff() {
    let band = Band::PAPER;
    let solve = |cutoff: &str| {
        let s =
            Scenario::load(&format!("{}/assets/curved-r300.toml", env!("CARGO_MANIFEST_DIR")), &[cutoff.to_string()])
                .unwrap();
        let analysis = Analysis::run(&s).unwrap();
        analysis.stability.eigenvalues(&SolveParameters::from_scenario(&s), band).unwrap()
    };
    let base = solve("analysis.cutoff_hz=2400");
    let raised = solve("analysis.cutoff_hz=3600");
    let unstable: Vec<_> = base.iter().filter(|e| e.damping_ratio < UNSTABLE).collect();
    assert!(!unstable.is_empty());
    for e in unstable {
        // Nearest in λ, not in f: without dampers λ and −λ̄ (stable and unstable) share a frequency.
        let near = raised
            .iter()
            .min_by(|a, b| (a.lambda() - e.lambda()).norm().total_cmp(&(b.lambda() - e.lambda()).norm()))
            .unwrap();
        let (df, dz) =
            ((near.frequency_hz - e.frequency_hz).abs() / e.frequency_hz, (near.damping_ratio - e.damping_ratio).abs());
        println!(
            "{:.3} Hz zeta {:.5} -> {:.3} Hz zeta {:.5}",
            e.frequency_hz, e.damping_ratio, near.frequency_hz, near.damping_ratio
        );
        assert!(df < 0.005 && dz < 5e-4, "{e:?} moved to {near:?}");
    }
}

/// A second solver on the same matrices: without dampers a solve takes the
/// secular equation; its eigenvalues in the band equal the dense QR's of the
/// same projected pencil one for one (1e-9 relative), and its eigenpairs
/// satisfy that dense pencil to a backward error of 1e-10. At μ = 0.4 and
/// 0.8 with constant friction, and with the friction–velocity law of the
/// scenario file switched on (μ = 0.4, α < 0 at the sliding speed).
#[test]
fn secular_equation_equals_dense_qr_on_the_curved_model() {
    let band = Band::PAPER;
    let analysis = curved();
    let base = SolveParameters::from_scenario(&analysis.model.scenario);
    let sloped = {
        let mut s = analysis.model.scenario.clone();
        s.friction.velocity.enabled = true;
        SolveParameters::from_scenario(&s)
    };
    assert!(sloped.slope < 0.0, "{sloped:?}");
    for params in [SolveParameters { mu: 0.4, ..base }, SolveParameters { mu: 0.8, ..base }, sloped] {
        let mu = params.mu;
        let solution = analysis.solve(&params, band, Shapes::None).unwrap();
        assert_eq!(solution.method, EigenMethod::SecularEquation);
        let pencil = analysis.stability.pencil(&params).unwrap();
        let mut dense = analysis.stability.in_band(&quadratic_eigenvalues(&pencil).unwrap(), band);
        assert_eq!(solution.eigenvalues.len(), dense.len(), "μ = {mu}");
        for e in &solution.eigenvalues {
            let (index, distance) = dense
                .iter()
                .enumerate()
                .map(|(i, d)| (i, (d.lambda() - e.lambda()).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(distance <= 1e-9 * e.lambda().norm(), "μ = {mu}: {e:?}, nearest dense {:?}", dense[index]);
            dense.swap_remove(index);
        }
        let k = pencil.mass.nrows();
        let (norm_m, norm_c, norm_k) = (pencil.mass.norm_l2(), pencil.damping.norm_l2(), pencil.stiffness.norm_l2());
        for (e, eta) in solution.eigenvalues.iter().zip(&solution.modal).step_by(7) {
            let l = e.lambda();
            let residual = (0..k)
                .map(|i| {
                    (0..k)
                        .map(|j| {
                            eta[j]
                                * (l * l * pencil.mass[(i, j)] + l * pencil.damping[(i, j)] + pencil.stiffness[(i, j)])
                        })
                        .sum::<c64>()
                        .norm_sqr()
                })
                .sum::<f64>()
                .sqrt();
            let relative = residual / ((l.norm_sqr() * norm_m + l.norm() * norm_c + norm_k) * eta.norm_l2());
            assert!(relative <= 1e-10, "{params:?}, {:.3} Hz: backward error {relative:e}", e.frequency_hz);
        }
    }
}

/// The wheelset's Craig–Bampton reduction against the whole tied system
/// solved directly (`analysis.wheelset_cutoff_factor = 0`, block Lanczos on
/// all 37 759 DOFs): every flexible normal mode below the cutoff is an upper
/// bound of the direct one (Rayleigh–Ritz) within 1e-5 relative, and the
/// unstable eigenvalues at μ = 0.4 agree within 1e-5 in f and 5e-5 in ζ.
/// (Measured: 1.5e-6 for the modes, 1.7e-7 and 2.3e-6 for the unstable ones.)
#[test]
fn craig_bampton_wheelset_matches_the_whole_tied_solve() {
    let band = Band::PAPER;
    let reduced = curved();
    assert!(reduced.normal.modes.map.is_some(), "the curved scenario reduces its wheelset");
    let whole = {
        let s = Scenario::load(
            &format!("{}/assets/curved-r300.toml", env!("CARGO_MANIFEST_DIR")),
            &["analysis.wheelset_cutoff_factor=0".to_string()],
        )
        .unwrap();
        Analysis::run(&s).unwrap()
    };
    assert!(whole.normal.modes.map.is_none());
    let (a, b) = (&reduced.normal.modes.modes.eigenvalues, &whole.normal.modes.modes.eigenvalues);
    assert_eq!(a.len(), b.len(), "modes below the cutoff");
    let one_hz = (2.0 * std::f64::consts::PI).powi(2);
    for (j, (&cb, &direct)) in a.iter().zip(b).enumerate().filter(|(_, (_, &d))| d > one_hz) {
        let relative = (cb.sqrt() - direct.sqrt()) / direct.sqrt();
        assert!(
            relative > -1e-9 && relative < 1e-5,
            "mode {j}: {} Hz vs {} Hz",
            cb.sqrt() / std::f64::consts::TAU,
            direct.sqrt() / std::f64::consts::TAU
        );
    }
    let params = SolveParameters::from_scenario(&reduced.model.scenario);
    let cb = reduced.stability.eigenvalues(&params, band).unwrap();
    let direct = whole.stability.eigenvalues(&params, band).unwrap();
    let unstable: Vec<_> = direct.iter().filter(|e| e.damping_ratio < UNSTABLE).collect();
    assert!(!unstable.is_empty());
    for e in unstable {
        let near = cb
            .iter()
            .min_by(|x, y| (x.lambda() - e.lambda()).norm().total_cmp(&(y.lambda() - e.lambda()).norm()))
            .unwrap();
        let (df, dz) =
            ((near.frequency_hz - e.frequency_hz).abs() / e.frequency_hz, (near.damping_ratio - e.damping_ratio).abs());
        assert!(df < 1e-5 && dz < 5e-5, "direct {e:?}, reduced {near:?}");
    }
}
