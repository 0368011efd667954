//! `railmodes sweep`, `merge` and `threshold` on a coarse curved-track
//! model: a sweep's rows against single `solve` runs at the same
//! parameters, the table read back, shards merged (table and plots) against
//! the whole sweep, an interrupted sweep's table, bad `--vary` arguments,
//! and thresholds confirmed by independent `solve` runs on either side.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};

use railmodes::study::plan::Plan;
use railmodes::study::sweep::{run, Progress, SweepOptions};
use railmodes::study::table::{RowStream, Table};
use railmodes::study::vary::parse_all;

use crate::support::railmodes;

const CURVED: &str = "assets/curved-r300.toml";
/// A coarse mesh on 12 m rails (seconds per normal-mode analysis) and a
/// band to match, with Timoshenko rails: the threshold cases' ranges were
/// chosen on them (with the default Vlasov rails this coarse model has no
/// crossing in C_V over 0:14500 and one in μ over 0.06:0.8).
const COARSE: [&str; 6] = [
    "track.rail_beam=timoshenko",
    "mesh.wheel_circumferential_divisions=8",
    "mesh.wheel_element_size=0.08",
    "mesh.rail_element_length=0.1",
    "track.rail_length=12",
    "analysis.cutoff_hz=800",
];
const BAND: &str = "20:400";

fn succeeds(args: &[&str]) -> String {
    let out = railmodes(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{args:?}: {stderr}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `args` with the coarse-mesh overrides as `--set`.
fn coarse<'a>(args: &[&'a str]) -> Vec<&'a str> {
    let mut all = args.to_vec();
    for set in COARSE {
        all.extend(["--set", set]);
    }
    all.extend(["--band", BAND]);
    all
}

/// Each case (extra arguments after `base`, a text the error must contain)
/// exits 1 with one line on stderr that names the fault, without a panic.
fn fails_in_one_line(base: &[&str], cases: &[(&[&str], &str)]) {
    for (extra, needle) in cases {
        let mut args = base.to_vec();
        args.extend(*extra);
        let out = railmodes(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(needle) && !stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("railmodes-study-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-6)
}

/// Rows of (f, ζ, wavelength) by ascending frequency.
type Modes = Vec<(f64, f64, f64)>;

fn solve_csv(path: &Path) -> Modes {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (f, z, w) = (col("frequency_hz"), col("damping_ratio"), col("wavelength_m"));
    let mut modes: Modes = lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (v[f].parse().unwrap(), v[z].parse().unwrap(), v[w].parse().unwrap())
        })
        .collect();
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    modes
}

/// The sweep's rows equal single solves: two stiffness groups (two sets of
/// normal modes, the second on the first's wheelset reduction) and two
/// friction coefficients each; one parameter set per group is re-solved
/// alone with `solve --set` (a reduction of its own). The table reads back with
/// its documented header, and the plots are PNG images. Two shards merged,
/// by hand and by `scripts/sweep-shards.sh` (GNU parallel), give the same
/// table and the same plots to the byte.
#[test]
fn sweep_rows_equal_single_solves_and_merged_shards_equal_the_sweep() {
    let dir = scratch("rows");
    let out = dir.join("sweep");
    let vary = ["--vary", "sleeper.k_v=30e6,40e6", "--vary", "mu=0.3,0.5"];
    let mut args = coarse(&["sweep", "--scenario", CURVED, "--quiet", "--out", out.to_str().unwrap()]);
    args.extend(vary);
    let stdout = succeeds(&args);
    assert!(
        stdout.contains("4 of 4 parameter sets solved (2 normal-mode analyses, 1 on a kept wheelset reduction)"),
        "{stdout}"
    );
    let table = Table::read(&out.join("modes.csv")).unwrap();
    assert_eq!(table.keys, ["sleeper.k_v", "friction.mu"]);
    let first_line = std::fs::read_to_string(out.join("modes.csv")).unwrap().lines().next().unwrap().to_string();
    assert_eq!(
        first_line,
        "combination,sleeper.k_v,friction.mu,mu,slope,mode,frequency_hz,damping_ratio,real,imag,wavelength_m,\
         high_rail_share,low_rail_share,wheelset_share,unstable,mode_id"
    );
    assert!(table.rows.windows(2).all(|w| (w[0].combination, w[0].mode) < (w[1].combination, w[1].mode)));
    assert!(table.rows.iter().all(|r| r.mode_id.is_some()));

    for (combination, k_v, mu) in [(1, "30e6", "0.5"), (2, "40e6", "0.3")] {
        let csv = dir.join(format!("single-{combination}.csv"));
        let set_k = format!("sleeper.k_v={k_v}");
        let set_mu = format!("friction.mu={mu}");
        let args = coarse(&[
            "solve",
            "--scenario",
            CURVED,
            "--set",
            &set_k,
            "--set",
            &set_mu,
            "--shapes",
            "none",
            "--csv",
            csv.to_str().unwrap(),
        ]);
        succeeds(&args);
        let single = solve_csv(&csv);
        let swept: Modes = table
            .rows
            .iter()
            .filter(|r| r.combination == combination)
            .map(|r| (r.eigenvalue.frequency_hz, r.eigenvalue.damping_ratio, r.eigenvalue.wavelength))
            .collect();
        assert_eq!(swept.len(), single.len(), "combination {combination}");
        for (s, one) in swept.iter().zip(&single) {
            assert!(close(s.0, one.0) && (s.1 - one.1).abs() < 1e-9 && close(s.2, one.2), "{s:?} vs {one:?}");
        }
        let row = table.rows.iter().find(|r| r.combination == combination).unwrap();
        assert_eq!((row.values[0], row.mu), (k_v.parse().unwrap(), mu.parse().unwrap()));
    }

    for png in ["zeta-vs-frequency.png", "zeta-vs-friction.mu-001.png", "zeta-vs-friction.mu-002.png"] {
        let image = image::open(out.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        assert_eq!((image.width(), image.height()), (1440, 800), "{png}");
    }

    // Two shards (one stiffness group each), merged, equal the whole sweep.
    let mut shards = Vec::new();
    for k in 1..=2 {
        let shard = format!("{k}/2");
        let mut args =
            coarse(&["sweep", "--scenario", CURVED, "--quiet", "--out", out.to_str().unwrap(), "--shard", &shard]);
        args.extend(vary);
        succeeds(&args);
        shards.push(out.join(format!("modes-shard-{k}-of-2.csv")));
    }
    let merged = dir.join("merged.csv");
    let plots = dir.join("merged-plots");
    let mut args = vec!["merge"];
    args.extend(shards.iter().rev().map(|p| p.to_str().unwrap()));
    args.extend([
        "--out",
        merged.to_str().unwrap(),
        "--plots",
        plots.to_str().unwrap(),
        "--band",
        BAND,
        "--name",
        "curved-r300",
    ]);
    succeeds(&args);
    // The same plots as the unsharded sweep's, to the byte.
    for png in ["zeta-vs-frequency.png", "zeta-vs-friction.mu-001.png", "zeta-vs-friction.mu-002.png"] {
        let (ours, sweep) = (std::fs::read(plots.join(png)).unwrap(), std::fs::read(out.join(png)).unwrap());
        assert!(ours == sweep, "{png}: merge --plots differs from the sweep's plot");
    }
    let same_as_the_sweep = |merged: &Path| {
        let merged = Table::read(merged).unwrap();
        assert_eq!(merged.rows.len(), table.rows.len());
        for (m, t) in merged.rows.iter().zip(&table.rows) {
            assert_eq!(
                (m.combination, m.mode, &m.values, m.mode_id, m.unstable),
                (t.combination, t.mode, &t.values, t.mode_id, t.unstable)
            );
            assert!(close(m.eigenvalue.frequency_hz, t.eigenvalue.frequency_hz), "{m:?} vs {t:?}");
            assert!((m.eigenvalue.damping_ratio - t.eigenvalue.damping_ratio).abs() < 1e-9, "{m:?} vs {t:?}");
        }
    };
    same_as_the_sweep(&merged);

    // The same as a user runs it: scripts/sweep-shards.sh, the shards side
    // by side under GNU parallel, then merged with the plots.
    let scripted = dir.join("scripted");
    let mut args = vec!["scripts/sweep-shards.sh", "2", scripted.to_str().unwrap()];
    args.extend(coarse(&["--scenario", CURVED]));
    args.extend(vary);
    let run = Command::new("bash")
        .args(&args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("RAILMODES", env!("CARGO_BIN_EXE_railmodes"))
        .env("MERGE_ARGS", format!("--band {BAND} --name curved-r300"))
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    same_as_the_sweep(&scripted.join("modes.csv"));
    for png in ["zeta-vs-frequency.png", "zeta-vs-friction.mu-001.png", "zeta-vs-friction.mu-002.png"] {
        let (ours, sweep) = (std::fs::read(scripted.join(png)).unwrap(), std::fs::read(out.join(png)).unwrap());
        assert!(ours == sweep, "{png}: scripts/sweep-shards.sh differs from the sweep's plot");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A μ at which a wheel lifts off (0.9 on the curved scenario: N_R < 0,
/// `railmodes statics`) is a parameter set with no static state: named in
/// the summary, no rows in the table, and not a failure of the sweep.
#[test]
fn a_lift_off_set_is_reported_and_the_sweep_goes_on() {
    let dir = scratch("lift-off");
    let out = dir.join("sweep");
    let mut args = coarse(&["sweep", "--scenario", CURVED, "--quiet", "--out", out.to_str().unwrap()]);
    args.extend(["--vary", "mu=0.4,0.9"]);
    let stdout = succeeds(&args);
    assert!(stdout.contains("1 of 2 parameter sets solved"), "{stdout}");
    assert!(stdout.contains("1 parameter sets have no static state"), "{stdout}");
    assert!(stdout.contains("friction.mu=0.9") && stdout.contains("would lift off"), "{stdout}");
    let table = Table::read(&out.join("modes.csv")).unwrap();
    assert!(!table.rows.is_empty() && table.rows.iter().all(|r| r.mu == 0.4), "{:?}", table.rows.first());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A damped sweep says how each step was solved, and takes the fast path
/// where it can: a μ line at fixed dampers is solved on one damped base
/// (built before its steps), and damper values each seen once are dense QR
/// first requests; two C_V values crossed with two μ build a base per C_V.
#[test]
fn damped_sweep_steps_report_their_method() {
    let dir = scratch("damped-methods");
    let cases: [(&[&str], &str); 3] = [
        (&["--vary", "mu=0.3,0.4,0.5"], "complex step: 3 by secular equation on the damped base"),
        (&["--vary", "sleeper.c_v=10000,20000"], "complex step: 2 by dense QR (new dampers)"),
        (
            &["--vary", "sleeper.c_v=10000,20000", "--vary", "mu=0.3,0.4"],
            "complex step: 4 by secular equation on the damped base",
        ),
    ];
    for (i, (vary, method)) in cases.into_iter().enumerate() {
        let out = dir.join(format!("sweep-{i}"));
        let mut args = coarse(&["sweep", "--scenario", DAMPED, "--quiet", "--out", out.to_str().unwrap()]);
        args.extend(vary);
        let stdout = succeeds(&args);
        let line = stdout.lines().find(|l| l.starts_with("complex step: ")).unwrap_or_default();
        assert_eq!(line, method, "{vary:?}: {stdout}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Raises the stop flag when the first parameter set is finished, as the
/// Ctrl-C handler does.
struct StopAfterFirst<'a>(&'a AtomicBool);

impl Progress for StopAfterFirst<'_> {
    fn finished(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
}

/// An interrupted sweep: the streamed table holds whole parameter sets only
/// and reads back; the sets not started are counted, not lost silently.
#[test]
fn interrupted_sweep_leaves_a_valid_table_of_the_finished_sets() {
    let dir = scratch("stop");
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(CURVED)).unwrap();
    let overrides: Vec<String> = COARSE.iter().map(|s| s.to_string()).collect();
    let plan = Plan::new(&text, CURVED, &overrides, parse_all(&["mu=0.2:0.9:0.1".into()]).unwrap(), None).unwrap();
    let path = dir.join("modes.csv");
    let stream = RowStream::create(&path, &["friction.mu".to_string()]).unwrap();
    let stop = AtomicBool::new(false);
    let options =
        SweepOptions { band: railmodes::solver::analysis::band::Band::new(20.0, 400.0).unwrap(), zeta: -0.001 };
    let outcome = run(&plan, options, Some(&stream), &stop, &StopAfterFirst(&stop));
    let streamed = Table::read(&path).unwrap();
    let sets = |t: &Table| {
        let mut c: Vec<usize> = t.rows.iter().map(|r| r.combination).collect();
        c.dedup();
        c.len()
    };
    assert!(outcome.skipped > 0 && outcome.failures.is_empty(), "skipped {}", outcome.skipped);
    assert_eq!(sets(&outcome.table) + outcome.skipped, plan.combinations.len());
    assert_eq!(streamed.rows.len(), outcome.table.rows.len());
    let mut sorted = streamed.clone();
    sorted.sort();
    for (s, o) in sorted.rows.iter().zip(&outcome.table.rows) {
        assert_eq!((s.combination, s.mode, s.eigenvalue), (o.combination, o.mode, o.eigenvalue));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Bad `--vary`, `--shard` and unknown keys fail at once in one line that
/// names the fault, before any analysis.
#[test]
fn bad_vary_is_one_line_naming_the_fault() {
    let cases: [(&[&str], &str); 5] = [
        (&["--vary", "mu=0:0.8"], "--vary mu: `0:0.8` is not a range a:b:step"),
        (&["--vary", "mu=0.8:0:0.1"], "range end 0 is below its start 0.8"),
        (&["--vary", "mu0.3"], "--vary expects KEY=SPEC"),
        (&["--vary", "sleeper.kv=1,2"], "--vary names an unknown key `sleeper.kv`"),
        (&["--vary", "mu=0.2,0.3", "--shard", "3/2"], "--shard expects K/N"),
    ];
    fails_in_one_line(&["sweep", "--scenario", CURVED, "--out", "/nonexistent-dir/sweep"], &cases);
    assert!(!Path::new("/nonexistent-dir").exists());
}

/// Ctrl-C (SIGINT) part way: the command stops with an error naming how
/// many parameter sets are in the table, and the table reads back sorted,
/// each parameter set with its modes 0, 1, … in full.
#[test]
fn ctrl_c_leaves_a_valid_table_of_the_finished_sets() {
    let dir = scratch("sigint");
    let out = dir.join("sweep");
    let mut args = coarse(&["sweep", "--scenario", CURVED, "--quiet", "--out", out.to_str().unwrap()]);
    args.extend(["--vary", "mu=0.2:0.8:0.002"]);
    let child = Command::new(env!("CARGO_BIN_EXE_railmodes"))
        .args(&args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Interrupt once the first parameter set is in the table.
    let table = out.join("modes.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&table).map_or(true, |t| t.lines().count() < 2) {
        assert!(started.elapsed().as_secs() < 120, "no row after two minutes");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("error: interrupted: ") && stderr.contains(" of 301 parameter sets are in "), "{stderr}");
    let table = Table::read(&table).unwrap();
    let mut sets: Vec<usize> = table.rows.iter().map(|r| r.combination).collect();
    sets.dedup();
    assert!(!sets.is_empty() && sets.len() < 301, "{} sets", sets.len());
    assert!(table.rows.windows(2).all(|w| (w[0].combination, w[0].mode) < (w[1].combination, w[1].mode)));
    for &c in &sets {
        let modes: Vec<usize> = table.rows.iter().filter(|r| r.combination == c).map(|r| r.mode).collect();
        assert_eq!(modes, (0..modes.len()).collect::<Vec<_>>(), "set {c}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The most negative ζ of a `solve` run (the binary, on its own model) of
/// `scenario` with `sets`, and that mode's frequency.
fn solve_most_unstable(dir: &Path, scenario: &str, sets: &[String]) -> (f64, f64) {
    let csv = dir.join(format!("solve-{}.csv", sets.join("-").replace(['=', '.'], "_")));
    let mut args = vec!["solve", "--scenario", scenario, "--shapes", "none", "--csv", csv.to_str().unwrap()];
    for set in sets {
        args.extend(["--set", set]);
    }
    succeeds(&coarse(&args));
    solve_csv(&csv).into_iter().map(|m| (m.1, m.0)).min_by(|x, y| x.0.total_cmp(&y.0)).unwrap()
}

/// The value after `label` in the threshold's output.
fn value_after(stdout: &str, label: &str) -> String {
    let rest = &stdout[stdout.find(label).unwrap_or_else(|| panic!("no `{label}` in {stdout}")) + label.len()..];
    rest.split([' ', ',', '(']).next().unwrap().to_string()
}

const DAMPED: &str = "assets/curved-r300-damped.toml";

/// The threshold's bracket for μ (curved, without and with damping) and
/// for the vertical sleeper damper C_V (damped curve with C_L = 0, μ 0.4;
/// unstable at the lower end) is confirmed by two independent `solve` runs
/// at its ends: stable at one (no ζ below −0.001 in the band), unstable at
/// the other, with the most unstable mode the threshold reports. Every key
/// reuses one set of normal modes, and every step takes the one method its
/// key allows: the secular equation without dampers, the damped base's for
/// μ at fixed dampers (built for the first step), the dense QR for C_V
/// (every step a first request at new dampers, no base worth building).
#[test]
fn threshold_brackets_are_confirmed_by_independent_solves() {
    let dir = scratch("threshold");
    // Without the published lateral loads the flange needs no friction to
    // stay on its rail, so the static state exists from μ = 0 and μ_c lies
    // inside the search (with them this coarse model is unstable already
    // where the state begins, μ 0.052).
    let unloaded = ["suspension.force_lateral_left=0", "suspension.force_lateral_right=0"];
    let cases = [
        (CURVED, &unloaded[..], "mu", "0:0.8", "0.005", "secular equation"),
        (DAMPED, &unloaded[..], "mu", "0:0.8", "0.005", "secular equation on the damped base"),
        (DAMPED, &["sleeper.c_l=0"][..], "sleeper.c_v", "0:14500", "200", "dense QR (new dampers)"),
    ];
    for (scenario, base, param, range, tolerance, method) in cases {
        let mut args =
            vec!["threshold", "--scenario", scenario, "--param", param, "--range", range, "--tolerance", tolerance];
        for set in base {
            args.extend(["--set", set]);
        }
        let stdout = succeeds(&coarse(&args));
        assert!(stdout.contains(" 1 normal-mode solves") && stdout.contains("one set of normal modes"), "{stdout}");
        let methods = stdout.lines().find(|l| l.starts_with("complex step: ")).unwrap_or_default();
        assert!(methods.ends_with(&format!(" by {method}")) && !methods.contains(','), "{param}: {methods}");
        let (stable, unstable) = (value_after(&stdout, "stable at "), value_after(&stdout, "unstable at "));
        let (a, b): (f64, f64) = (stable.parse().unwrap(), unstable.parse().unwrap());
        assert!(a != b && (a - b).abs() <= tolerance.parse::<f64>().unwrap(), "{stdout}");
        let key = if param == "mu" { "friction.mu" } else { param };
        let at = |value: &str| {
            let mut sets: Vec<String> = base.iter().map(|s| s.to_string()).collect();
            sets.push(format!("{key}={value}"));
            solve_most_unstable(&dir, scenario, &sets)
        };
        let (at_stable, at_unstable) = (at(&stable), at(&unstable));
        println!(
            "{param}: stable at {a} (solve: zeta {:.5}), unstable at {b} (solve: zeta {:.5} at {:.3} Hz)",
            at_stable.0, at_unstable.0, at_unstable.1
        );
        assert!(
            at_stable.0 >= -0.001 && at_unstable.0 < -0.001,
            "{param}: {stdout}; solve: {at_stable:?} at {a}, {at_unstable:?} at {b}"
        );
        assert!(stdout.contains(&format!("f {:.3} Hz, zeta {:.5}", at_unstable.1, at_unstable.0)), "{stdout}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A threshold that cannot be bracketed, or asked badly, fails in one line
/// that says why.
#[test]
fn threshold_without_a_crossing_names_both_ends() {
    let cases: [(&[&str], &str); 6] = [
        (
            &[
                "--param",
                "mu",
                "--range",
                "0:0.01",
                "--set",
                "suspension.force_lateral_left=0",
                "--set",
                "suspension.force_lateral_right=0",
            ],
            "--param friction.mu: stable at both ends of the interval: most negative zeta ",
        ),
        (&["--param", "mu", "--range", "0.06:0.8"], "--param friction.mu: unstable at both ends of the interval"),
        (&["--param", "mu", "--range", "0:0.01"], "--param friction.mu: the static state exists nowhere in 0:0.01"),
        (&["--param", "sleeper.k_v"], "--param sleeper.k_v needs --range LOW:HIGH"),
        (&["--param", "sleeper.kv", "--range", "1:2"], "--param names an unknown key `sleeper.kv`"),
        (&["--param", "mu", "--range", "0.5:0.1"], "--range expects LOW:HIGH with LOW < HIGH"),
    ];
    fails_in_one_line(&coarse(&["threshold", "--scenario", CURVED]), &cases);
}
