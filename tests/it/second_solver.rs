//! A second solver on the same matrices: the default curved model's K, M and
//! contact ties are exported by `railmodes modes --export-matrices`, rebuilt
//! independently by `scripts/check_modes.py` and solved with scipy's
//! shift-invert `eigsh`; the lowest 100 frequencies must agree with
//! railmodes' to 1e-6 relative. Needs python3 with numpy and scipy (`.ci/run`
//! installs them).

use std::process::Command;

#[test]
fn scipy_eigsh_agrees_with_railmodes_on_the_lowest_100_modes() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::env::temp_dir().join(format!("railmodes-second-solver-{}", std::process::id()));
    let csv = dir.join("modes.csv");
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_railmodes"))
        .current_dir(root)
        .args(["modes", "--scenario", "assets/curved-r300.toml", "--export-matrices"])
        .arg(&dir)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success(), "railmodes failed: {}", String::from_utf8_lossy(&out.stderr));
    let check = Command::new("python3")
        .current_dir(root)
        .arg("scripts/check_modes.py")
        .arg(&dir)
        .arg(&csv)
        .args(["--count", "100", "--rtol", "1e-6"])
        .output()
        .expect("python3 must be installed (see .ci/run)");
    let report = String::from_utf8_lossy(&check.stdout);
    println!("{report}{}", String::from_utf8_lossy(&check.stderr));
    std::fs::remove_dir_all(&dir).ok();
    assert!(check.status.success(), "scipy disagrees:\n{report}");
    assert!(report.contains("100 modes"), "{report}");
}

/// The complex step against scipy, on the matrices `solve --export-matrices`
/// writes: (1) LAPACK's eigenvalues of the projected pencil equal railmodes'
/// in the band to 1e-6 relative (same matrices, another solver); (2) the two
/// most unstable eigenvalues agree with a shift-invert solve of the full
/// reduced non-symmetric system of eq. (25) (sparse LU, no projection) within
/// 0.5 % in f and 5e-4 in ζ. The CSV and JSON of the same run are checked
/// against their documented layout.
#[test]
fn scipy_agrees_on_the_complex_eigenvalues_projected_and_full() {
    let root = env!("CARGO_MANIFEST_DIR");
    let dir = std::env::temp_dir().join(format!("railmodes-complex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (json, csv) = (dir.join("solution.json"), dir.join("modes.csv"));
    let out = Command::new(env!("CARGO_BIN_EXE_railmodes"))
        .current_dir(root)
        .args(["solve", "--scenario", "assets/curved-r300.toml", "--export-matrices"])
        .arg(&dir)
        .arg("--json")
        .arg(&json)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success(), "railmodes failed: {}", String::from_utf8_lossy(&out.stderr));

    let table = std::fs::read_to_string(&csv).unwrap();
    let mut lines = table.lines();
    assert_eq!(lines.next(), Some(railmodes::export::solution::CSV_HEADER));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let width = railmodes::export::solution::CSV_HEADER.split(',').count();
    assert!(!rows.is_empty() && rows.iter().all(|r| r.len() == width));
    let solution: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(solution["format"], railmodes::export::solution::SOLUTION_FORMAT);
    assert_eq!(solution["eigenvalues"].as_array().unwrap().len(), rows.len());
    let ndof = solution["geometry"]["ndof"].as_u64().unwrap() as usize;
    let translations: Vec<usize> = solution["geometry"]["first_dof"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|d| (0..3).map(move |k| d.as_u64().unwrap() as usize + k))
        .collect();
    assert!(!solution["modes"].as_array().unwrap().is_empty(), "no unstable mode shapes in the JSON");
    for mode in solution["modes"].as_array().unwrap() {
        let (re, im) = (mode["shape_re"].as_array().unwrap(), mode["shape_im"].as_array().unwrap());
        assert_eq!((re.len(), im.len()), (ndof, ndof));
        let at = |d: usize| (re[d].as_f64().unwrap(), im[d].as_f64().unwrap());
        let largest =
            translations.iter().map(|&d| at(d)).max_by(|a, b| a.0.hypot(a.1).total_cmp(&b.0.hypot(b.1))).unwrap();
        assert!(
            (largest.0 - 1.0).abs() < 1e-12 && largest.1.abs() < 1e-12,
            "largest translation {largest:?}, not 1 + 0i"
        );
    }

    let check = Command::new("python3")
        .current_dir(root)
        .arg("scripts/check_complex.py")
        .arg(&dir)
        .args(["--full", "2"])
        .output()
        .expect("python3 must be installed (see .ci/run)");
    let report = String::from_utf8_lossy(&check.stdout);
    println!("{report}{}", String::from_utf8_lossy(&check.stderr));
    std::fs::remove_dir_all(&dir).ok();
    assert!(check.status.success(), "scipy disagrees:\n{report}");
    assert_eq!(report.matches(" ok ").count(), 2, "{report}");
}
