//! CalculiX (`ccx`) as an independent solver of the same wheelset: the
//! wheelset on its primary suspension is exported by `railmodes export-inp
//! --wheelset-only`, solved by ccx's *FREQUENCY step (its own C3D20 / C3D15
//! elements, SPRING1 springs, SPOOLES + ARPACK), and its lowest frequencies
//! are compared with railmodes' normal modes of the same model: the wheelset
//! block of the assembled K and M (the wheelset has no stiffness coupling to
//! the rails except the contact ties, so that block is exactly the wheelset
//! on its suspension), solved with `railmodes::solver::numerics::eigen`.
//!
//! Needs `ccx` on the PATH (Debian/Ubuntu package calculix-ccx; `.ci/run`
//! installs it): without it the test fails, it does not skip.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use faer::sparse::{SparseColMat, Triplet};
use railmodes::solver::model::Model;
use railmodes::solver::numerics::eigen::{count_below, modes_below, LanczosOptions};
use railmodes::solver::scenario::Scenario;

use crate::support::railmodes;

const SCENARIO: &str = "assets/curved-r300.toml";
/// Non-zero modes compared.
const COMPARED: usize = 20;
/// Modes asked of ccx: the spin mode, the compared ones and a few more, so
/// that the last compared ones are not at the edge of ARPACK's search.
const REQUESTED: usize = COMPARED + 4;
/// Frequencies below this are the wheelset's free spin about its axle (the
/// suspension acts on the axle axis only), numerically zero in both solvers.
const SPIN_BELOW_HZ: f64 = 1.0;
const TOLERANCE: f64 = 0.01;

fn work_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("railmodes-calculix-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Eigenvalues ω² (rad/s)² of ccx's .dat file, in mode order.
fn ccx_eigenvalues(dat: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(dat).unwrap_or_else(|e| panic!("cannot read {}: {e}", dat.display()));
    let table = text
        .split("E I G E N V A L U E   O U T P U T")
        .nth(1)
        .unwrap_or_else(|| panic!("no eigenvalue table in {}", dat.display()));
    let table = table.split("P A R T I C I P A T I O N").next().unwrap_or(table);
    table
        .lines()
        .filter_map(|line| {
            let fields: Vec<&str> = line.split_whitespace().collect();
            match fields.as_slice() {
                [mode, eigenvalue, _, _, _] if mode.parse::<usize>().is_ok() => eigenvalue.parse::<f64>().ok(),
                _ => None,
            }
        })
        .collect()
}

/// The first `n` rows and columns of a sparse matrix.
fn leading_block(a: &SparseColMat<usize, f64>, n: usize) -> SparseColMat<usize, f64> {
    let (col_ptr, row_idx, val) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    let triplets: Vec<Triplet<usize, usize, f64>> = (0..n)
        .flat_map(|j| {
            (col_ptr[j]..col_ptr[j + 1]).filter(|&p| row_idx[p] < n).map(move |p| Triplet::new(row_idx[p], j, val[p]))
        })
        .collect();
    SparseColMat::try_new_from_triplets(n, n, &triplets).unwrap()
}

fn hz(omega2: f64) -> f64 {
    omega2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
}

/// The lowest `count` eigenvalues of the wheelset block of the model, by
/// spectrum slicing up to a cutoff raised until it holds them.
fn railmodes_eigenvalues(count: usize) -> Vec<f64> {
    let root = env!("CARGO_MANIFEST_DIR");
    let scenario = Scenario::load(&format!("{root}/{SCENARIO}"), &[]).unwrap();
    let model = Model::build(&scenario).unwrap();
    let n = 3 * model.wheelset.mesh.nodes.len();
    assert!(model.first_dof[..model.wheelset.mesh.nodes.len()].iter().enumerate().all(|(i, &d)| d == 3 * i));
    let k = leading_block(&model.matrices.stiffness, n);
    let m = leading_block(&model.matrices.mass, n);
    let mut lambda_max = (2.0 * std::f64::consts::PI * 500.0f64).powi(2);
    while count_below(&k, &m, lambda_max).unwrap() < count {
        lambda_max *= 2.0;
    }
    let modes = modes_below(&k, &m, lambda_max, &LanczosOptions::default()).unwrap();
    modes.eigenvalues[..count].to_vec()
}

#[test]
fn ccx_frequencies_of_the_wheelset_on_its_suspension_agree_with_railmodes_to_1_percent() {
    let dir = work_dir("wheelset");
    let deck = dir.join("wheelset.inp");
    let out = railmodes(&[
        "export-inp",
        "--scenario",
        SCENARIO,
        "--wheelset-only",
        "--modes",
        &REQUESTED.to_string(),
        "--out",
        deck.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "export-inp failed: {}", String::from_utf8_lossy(&out.stderr));

    let started = Instant::now();
    let ccx = Command::new("ccx").arg("-i").arg("wheelset").current_dir(&dir).output().unwrap_or_else(|e| {
        panic!(
            "cannot run `ccx` ({e}): install CalculiX, Debian/Ubuntu package calculix-ccx \
             (`apt-get install calculix-ccx`); CI installs it in .ci/run"
        )
    });
    let ccx_seconds = started.elapsed().as_secs_f64();
    let log = String::from_utf8_lossy(&ccx.stdout);
    assert!(ccx.status.success(), "ccx failed ({}), in {}:\n{log}", ccx.status, dir.display());
    let theirs = ccx_eigenvalues(&dir.join("wheelset.dat"));
    assert!(theirs.len() > COMPARED, "ccx returned {} modes, fewer than {}:\n{log}", theirs.len(), COMPARED + 1);

    let started = Instant::now();
    let ours = railmodes_eigenvalues(COMPARED + 1);
    let railmodes_seconds = started.elapsed().as_secs_f64();

    // The spin mode: exactly one numerically zero mode in each.
    let spin_limit = (2.0 * std::f64::consts::PI * SPIN_BELOW_HZ).powi(2);
    for (who, values) in [("railmodes", &ours), ("ccx", &theirs)] {
        let zero = values.iter().filter(|&&v| v < spin_limit).count();
        assert_eq!(zero, 1, "{who}: {zero} modes below {SPIN_BELOW_HZ} Hz, expected the spin mode alone: {values:?}");
    }
    println!(
        "spin mode: railmodes ω² = {:.3e}, ccx ω² = {:.3e} (rad/s)²; ccx {ccx_seconds:.1} s, railmodes (model + modes) {railmodes_seconds:.1} s",
        ours[0], theirs[0]
    );
    println!("{:>5} {:>12} {:>12} {:>10}", "mode", "railmodes Hz", "ccx Hz", "rel. diff");
    let mut worst: f64 = 0.0;
    for i in 1..=COMPARED {
        let (a, b) = (hz(ours[i]), hz(theirs[i]));
        let diff = (b - a) / a;
        worst = worst.max(diff.abs());
        println!("{:>5} {a:>12.4} {b:>12.4} {diff:>10.2e}", i + 1);
    }
    println!("largest relative difference over modes 2..={}: {worst:.2e}", COMPARED + 1);
    assert!(worst < TOLERANCE, "ccx and railmodes differ by {worst:.3e} > {TOLERANCE} (files in {})", dir.display());
    std::fs::remove_dir_all(&dir).ok();
}

/// An unwritable deck path is one line on stderr, before the model is built,
/// and leaves no file.
#[test]
fn export_inp_to_an_unwritable_path_fails_in_one_line() {
    let out = railmodes(&["export-inp", "--scenario", SCENARIO, "--out", "/nonexistent-dir/model.inp"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains("cannot write /nonexistent-dir/model.inp"), "{stderr}");
    assert!(!Path::new("/nonexistent-dir").exists());
}

/// The solid rail: the CHN60 section mesh extruded over 0.6 m (what
/// `track.solid_length` builds), simply supported (end planes held in their
/// own plane, the mid-span plane axially), solved by ccx from a deck of the
/// same nodes and C3D15 elements and by railmodes' assembly and eigen
/// solver; the lowest modes agree within 0.5 % (measured: 4.3e-5 at most).
#[test]
fn ccx_frequencies_of_a_simply_supported_solid_rail_agree_with_railmodes() {
    use glam::DVec3;
    use railmodes::solver::model::assembly::{Assembler, Dampers};
    use railmodes::solver::model::constraints::DofReduction;
    use railmodes::solver::model::rail_solid::RailSolid;
    use railmodes::solver::model::section::RailProfile;
    use railmodes::solver::model::section_mesh::SectionMesh;
    use railmodes::solver::scenario::material::Material;
    use std::fmt::Write as _;

    const MODES: usize = 8;
    let (span, layers) = (0.6, 16);
    let profile = RailProfile::chn60().unwrap();
    let section = SectionMesh::new(&profile, 0.012).unwrap();
    let stations: Vec<f64> = (0..=layers).map(|k| span * k as f64 / layers as f64).collect();
    let rail = RailSolid::extrude(&section, &stations, |p, x| DVec3::new(x, p.x, p.y));
    let material = Material::default();
    let mut held: Vec<(usize, usize)> =
        [0, layers].iter().flat_map(|&k| rail.station(k).iter().flat_map(|&n| [(n, 1), (n, 2)])).collect();
    held.extend(rail.station(layers / 2).iter().map(|&n| (n, 0)));

    // railmodes
    let ndof = 3 * rail.mesh.nodes.len();
    let mut assembler = Assembler::new(ndof);
    assembler.add_solid_mesh(&rail.mesh, 0, &material).unwrap();
    let matrices = assembler.finish(Dampers::NONE);
    let fixed: Vec<usize> = held.iter().map(|&(n, d)| 3 * n + d).collect();
    let reduction = DofReduction::new(ndof, &fixed, &[], |_| false).unwrap();
    let (k, m) = (reduction.reduce(&matrices.stiffness), reduction.reduce(&matrices.mass));
    let mut lambda_max = (2.0 * std::f64::consts::PI * 1000.0f64).powi(2);
    while count_below(&k, &m, lambda_max).unwrap() < MODES {
        lambda_max *= 1.5;
    }
    let ours = modes_below(&k, &m, lambda_max, &LanczosOptions::default()).unwrap().eigenvalues;

    // ccx
    let dir = work_dir("solid-rail");
    let mut deck = String::from("*HEADING\nrailmodes solid rail, simply supported\n*NODE, NSET=ALL\n");
    for (i, p) in rail.mesh.nodes.iter().enumerate() {
        // ccx reads a number of at most 20 characters.
        writeln!(deck, "{}, {:.13e}, {:.13e}, {:.13e}", i + 1, p.x, p.y, p.z).unwrap();
    }
    deck.push_str("*ELEMENT, TYPE=C3D15, ELSET=RAIL\n");
    for (e, nodes) in rail.mesh.wedge15.iter().enumerate() {
        let ids: Vec<String> = nodes.iter().map(|n| (n + 1).to_string()).collect();
        // ccx reads at most 16 entries per line: continue on the next.
        writeln!(deck, "{}, {},\n{}", e + 1, ids[..10].join(", "), ids[10..].join(", ")).unwrap();
    }
    writeln!(
        deck,
        "*MATERIAL, NAME=STEEL\n*ELASTIC\n{:e}, {}\n*DENSITY\n{}\n*SOLID SECTION, ELSET=RAIL, MATERIAL=STEEL\n*BOUNDARY",
        material.youngs_modulus, material.poisson_ratio, material.density
    )
    .unwrap();
    for &(n, d) in &held {
        writeln!(deck, "{}, {}, {}", n + 1, d + 1, d + 1).unwrap();
    }
    writeln!(deck, "*STEP\n*FREQUENCY\n{MODES}\n*END STEP").unwrap();
    std::fs::write(dir.join("rail.inp"), deck).unwrap();
    let ccx = Command::new("ccx").arg("-i").arg("rail").current_dir(&dir).output().expect("ccx on the PATH");
    let log = String::from_utf8_lossy(&ccx.stdout);
    assert!(ccx.status.success(), "ccx failed ({}), in {}:\n{log}", ccx.status, dir.display());
    let theirs = ccx_eigenvalues(&dir.join("rail.dat"));
    assert!(theirs.len() >= MODES, "ccx returned {} modes:\n{log}", theirs.len());
    println!("{:>5} {:>12} {:>12} {:>10}", "mode", "railmodes Hz", "ccx Hz", "rel. diff");
    let mut worst: f64 = 0.0;
    for i in 0..MODES {
        let (a, b) = (hz(ours[i]), hz(theirs[i]));
        worst = worst.max(((b - a) / a).abs());
        println!("{:>5} {a:>12.3} {b:>12.3} {:>10.2e}", i + 1, (b - a) / a);
    }
    assert!(worst < 0.005, "ccx and railmodes differ by {worst:.3e} (files in {})", dir.display());
    std::fs::remove_dir_all(&dir).ok();
}

/// The deck cannot hold the solid rail's couplings yet, nor the Vlasov
/// rails' warping DOFs (the default): a one-line refusal naming the key, and
/// no file.
#[test]
fn export_inp_of_a_solid_or_warping_rail_model_is_refused_in_one_line() {
    let dir = work_dir("solid-refused");
    let deck = dir.join("model.inp");
    let solid: &[&str] = &["--set", "track.solid_length=0.3", "--set", "mesh.rail_section_size=0.03"];
    for (sets, key) in [(solid, "track.solid_length"), (&[][..], "track.rail_beam")] {
        let mut args = vec!["export-inp", "--scenario", SCENARIO];
        args.extend(sets);
        args.extend(["--out", deck.to_str().unwrap()]);
        let out = railmodes(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(key), "{stderr}");
        assert!(!deck.exists());
    }
    std::fs::remove_dir_all(&dir).ok();
}
