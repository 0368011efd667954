//! Bad input, fuzzed (issue 19): seeded property-based mutations of a
//! scenario file, of each command's arguments and of a `solve --json` file
//! given to `export`, on a coarse model. Whatever the input, `railmodes`
//! either succeeds or exits 1 with one stderr line that names the fault; it
//! never panics, never aborts, never runs past a deadline, and writes no file
//! when it fails.
//!
//! The seeds are fixed, so CI tries the same cases every run; each property
//! prints how many cases it tried and the distinct error lines it saw.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::sample::select;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

use crate::support::railmodes;

const CURVED: &str = "assets/curved-r300.toml";
/// The coarse model: a solve in seconds in a test build.
const COARSE: [(&str, &str); 5] = [
    ("track.rail_length", "12"),
    ("mesh.rail_element_length", "0.1"),
    ("mesh.wheel_circumferential_divisions", "8"),
    ("mesh.wheel_element_size", "0.08"),
    ("analysis.cutoff_hz", "800"),
];
/// Longer than any honest run on the coarse model (a few seconds): a case
/// that takes this long is a hang or a resource blow-up the limits missed.
const DEADLINE: Duration = Duration::from_secs(120);
/// Values that go wrong: zero, negative, not a number, infinite, huge, tiny,
/// an integer past u32, and every wrong TOML type.
const LITERALS: [&str; 15] = [
    "0",
    "-1",
    "-2.5e6",
    "nan",
    "inf",
    "-inf",
    "1e300",
    "1e-300",
    "4294967296",
    "\"text\"",
    "\"\"",
    "true",
    "[1, 2]",
    "{ a = 1 }",
    "0.5",
];

/// A fresh, empty directory for one case's outputs.
fn case_dir(property: &str, case: usize) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("railmodes-fuzz-{}-{property}-{case}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every file under `dir`, recursively.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let path = entry.path();
        if path.is_dir() {
            files.extend(files_under(&path));
        } else {
            files.push(path);
        }
    }
    files
}

/// What one run did: exit code (None: killed by a signal) and stderr.
struct Run {
    code: Option<i32>,
    stderr: String,
}

/// Runs `railmodes` with a deadline; stdout is discarded, stderr kept in a
/// file beside (not inside) the case's output directory.
fn run_with_deadline(args: &[String], stderr_file: &Path) -> Result<Run, TestCaseError> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_railmodes"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(stderr_file).unwrap())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            return Err(TestCaseError::fail(format!("{args:?} ran past {DEADLINE:?}")));
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Ok(Run { code: status.code(), stderr: std::fs::read_to_string(stderr_file).unwrap_or_default() })
}

/// The contract: exit 0, or exit 1 with one line naming one of `names`, and
/// nothing left in `out_dir`. Returns the error line, if any.
fn check(args: &[String], out_dir: &Path, names: &[String]) -> Result<Option<String>, TestCaseError> {
    let run = run_with_deadline(args, &out_dir.with_extension("stderr"))?;
    let line = run.stderr.trim_end();
    prop_assert!(!line.contains("panicked"), "{args:?} panicked: {line}");
    match run.code {
        Some(0) => Ok(None),
        Some(1) => {
            prop_assert_eq!(line.lines().count(), 1, "{:?}: not one line: {}", args, line);
            prop_assert!(
                names.iter().any(|name| line.contains(name.as_str())),
                "{args:?}: the error names none of {names:?}: {line}"
            );
            let left = files_under(out_dir);
            prop_assert!(left.is_empty(), "{args:?} failed ({line}) but wrote {left:?}");
            Ok(Some(line.to_string()))
        }
        code => Err(TestCaseError::fail(format!("{args:?}: exit {code:?} (abort or signal): {line}"))),
    }
}

/// Consequences that a valid-looking number may have downstream, each
/// message naming its cause rather than the key: a wheel lifting off in the
/// static step, a model or mode count over the limits (which names the key to
/// lower), a band outside the modes, a threshold interval that no longer
/// brackets a crossing.
const CONSEQUENCES: [&str; 5] = ["would lift off", "lower ", "no static state", "cutoff", "give another --range"];

fn seeded(cases: u32, seed: u8) -> TestRunner {
    let config = Config { cases, failure_persistence: None, max_shrink_iters: 16, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
}

/// Runs `property` on `cases` seeded cases and reports what it saw.
fn fuzz<S: Strategy>(
    name: &str,
    cases: u32,
    seed: u8,
    strategy: S,
    property: impl Fn(usize, S::Value) -> Result<Option<String>, TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let seen = Mutex::new(BTreeSet::new());
    let count = Mutex::new(0usize);
    let result = seeded(cases, seed).run(&strategy, |value| {
        let case = {
            let mut count = count.lock().unwrap();
            *count += 1;
            *count
        };
        if let Some(line) = property(case, value)? {
            seen.lock().unwrap().insert(line);
        }
        Ok(())
    });
    let seen = seen.into_inner().unwrap();
    eprintln!("fuzz {name}: {} cases tried, {} distinct error lines:", count.into_inner().unwrap(), seen.len());
    for line in &seen {
        eprintln!("  {line}");
    }
    if let Err(e) = result {
        panic!("fuzz {name}: {e}");
    }
}

/// The coarse curved scenario as a TOML table.
fn coarse_table() -> toml::Table {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(CURVED)).unwrap();
    let mut table: toml::Table = text.parse().unwrap();
    for (key, value) in COARSE {
        *leaf_mut(&mut table, key).unwrap() = literal(value);
    }
    table
}

fn literal(text: &str) -> toml::Value {
    let table: toml::Table = format!("v = {text}").parse().unwrap();
    table["v"].clone()
}

fn leaf_mut<'a>(table: &'a mut toml::Table, key: &str) -> Option<&'a mut toml::Value> {
    let (head, rest) = key.split_once('.').map_or((key, None), |(h, r)| (h, Some(r)));
    match rest {
        None => table.get_mut(head),
        Some(rest) => leaf_mut(table.get_mut(head)?.as_table_mut()?, rest),
    }
}

/// The table at dotted path `path` ("" is the root).
fn table_mut<'a>(table: &'a mut toml::Table, path: &str) -> &'a mut toml::Table {
    if path.is_empty() {
        table
    } else {
        leaf_mut(table, path).unwrap().as_table_mut().unwrap()
    }
}

/// `command --scenario` the curved scenario, on the coarse model.
fn coarse_command(command: &str) -> Vec<String> {
    let mut args: Vec<String> = vec![command.into(), "--scenario".into(), CURVED.into()];
    for (key, value) in COARSE {
        args.extend(["--set".into(), format!("{key}={value}")]);
    }
    args
}

/// Every leaf's dotted key.
fn leaves(table: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in table {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(t) => leaves(t, &key, out),
            _ => out.push(key),
        }
    }
}

fn coarse_keys() -> Vec<String> {
    let mut keys = Vec::new();
    leaves(&coarse_table(), "", &mut keys);
    keys
}

/// One edit of a scenario file.
#[derive(Clone, Debug)]
enum Edit {
    /// The key's value replaced by a TOML literal.
    Set(String, &'static str),
    /// The key left out.
    Remove(String),
    /// An unknown key added to the key's table.
    Unknown(String),
    /// The key's table given a second time.
    DuplicateTable(String),
}

/// Whether `literal` is a value the key can never take, so the error must
/// name the key: a non-finite number, or another TOML type than the file's.
fn always_wrong(original: &toml::Value, literal: &toml::Value) -> bool {
    let number = |v: &toml::Value| v.is_float() || v.is_integer();
    let non_finite = literal.as_float().is_some_and(|x| !x.is_finite());
    let other_type = if number(original) { !number(literal) } else { original.type_str() != literal.type_str() };
    non_finite || other_type
}

/// A scenario file with one key's value, presence or table mutated, given
/// to `solve`: the error, when there is one, names the key (or the table, or
/// for a finite number, its consequence).
#[test]
fn mutated_scenario_files_fail_in_one_line_naming_the_key() {
    let keys = coarse_keys();
    let edit = prop_oneof![
        6 => (select(keys.clone()), select(LITERALS.to_vec())).prop_map(|(k, v)| Edit::Set(k, v)),
        1 => select(keys.clone()).prop_map(Edit::Remove),
        1 => select(keys.clone()).prop_map(Edit::Unknown),
        1 => select(keys.clone()).prop_map(Edit::DuplicateTable),
    ];
    fuzz("scenario files", 128, 19, edit, |case, edit| {
        let dir = case_dir("scenario", case);
        let out = dir.join("out");
        std::fs::create_dir_all(&out).unwrap();
        let mut table = coarse_table();
        let table_of = |key: &str| key.rsplit_once('.').map_or(String::new(), |(t, _)| t.to_string());
        let mut names = Vec::new();
        let mut appended = String::new();
        match &edit {
            Edit::Set(key, text) => {
                let value = literal(text);
                let slot = leaf_mut(&mut table, key).unwrap();
                if !always_wrong(slot, &value) {
                    names.extend(CONSEQUENCES.iter().map(|s| s.to_string()));
                }
                *slot = value;
                names.push(format!("`{key}`"));
            }
            Edit::Remove(key) => {
                let last = key.rsplit('.').next().unwrap();
                table_mut(&mut table, &table_of(key)).remove(last);
                names.push(format!("`{last}`"));
            }
            Edit::Unknown(key) => {
                table_mut(&mut table, &table_of(key)).insert("fuzz_extra".into(), toml::Value::Integer(1));
                names.push("fuzz_extra".into());
            }
            Edit::DuplicateTable(key) => {
                let parent = table_of(key);
                let parent = if parent.is_empty() { "vehicle".to_string() } else { parent };
                appended = format!("\n[{parent}]\nfuzz_extra = 1\n");
                names.push(parent.rsplit('.').next().unwrap().to_string());
            }
        }
        let path = dir.with_extension("toml");
        std::fs::write(&path, toml::to_string(&table).unwrap() + &appended).unwrap();
        let args: Vec<String> = [
            "solve",
            "--scenario",
            path.to_str().unwrap(),
            "--band",
            "20:400",
            "--json",
            out.join("solution.json").to_str().unwrap(),
            "--csv",
            out.join("modes.csv").to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let verdict = check(&args, &out, &names);
        std::fs::remove_dir_all(&dir).unwrap();
        let _ = std::fs::remove_file(&path);
        verdict
    });
}

/// Paths an output can not go to, even as root: under a file, a directory
/// where a file is asked for, in /proc.
const BAD_PATHS: [&str; 3] = ["Cargo.toml/out", "{dir}", "/proc/railmodes-fuzz"];

/// One command with valid arguments, and the values its flags may be
/// mutated to. `{dir}` is the case's output directory.
struct CommandCase {
    base: &'static [&'static str],
    /// Flag, its mutated values, and whether the flag writes into `{dir}`.
    flags: &'static [(&'static str, &'static [&'static str])],
}

const BANDS: &[&str] = &["20:400", "400:20", "20:1e9", "nan:400", "-5:400", "20:inf", "a:b", ":", "20", "", "300:300"];
const ZETAS: &[&str] = &["-0.001", "nan", "inf", "-inf", "abc", "1e300", "0"];
const SETS: &[&str] = &[
    "sleeper.k_v=-1",
    "sleeper.k_v=nan",
    "friction.mu=inf",
    "friction.mu=0.95",
    "friction.mu=0",
    "track.sleeper_spacing=1e-300",
    "track.sleeper_spacing=0.0001",
    "track.sleeper_width=1",
    "track.wheel_offset=1e9",
    "track.rail_length=0.5",
    "mesh.wheel_circumferential_divisions=0",
    "mesh.wheel_circumferential_divisions=3",
    "mesh.wheel_element_size=1e-300",
    "mesh.wheel_element_size=10",
    "material.poisson_ratio=0.5",
    "material.density=1e-300",
    "material.youngs_modulus=1e300",
    "vehicle.speed_kmh=0",
    "vehicle.creep=sideways",
    "contact.left_deg=90",
    "contact.right_deg=-89",
    "analysis.wheelset_cutoff_factor=0.5",
    "analysis.projection=abaqus",
    "no.such=1",
    "sleeper.k_v",
    "=1",
    "sleeper.k_v==1",
];

const COMMANDS: &[CommandCase] = &[
    CommandCase {
        base: &["solve", "--band", "20:400", "--json", "{dir}/solution.json"],
        flags: &[
            ("--set", SETS),
            ("--band", BANDS),
            ("--zeta", ZETAS),
            ("--shapes", &["none", "all", "bogus"]),
            ("--json", &BAD_PATHS),
            ("--csv", &BAD_PATHS),
            ("--export-matrices", &["Cargo.toml/m", "/proc/railmodes-fuzz", "{dir}/m"]),
        ],
    },
    CommandCase {
        base: &["modes", "--csv", "{dir}/modes.csv"],
        flags: &[("--set", SETS), ("--json", &BAD_PATHS), ("--csv", &BAD_PATHS)],
    },
    CommandCase {
        base: &["sweep", "--band", "20:400", "--vary", "mu=0.3,0.4", "--quiet", "--out", "{dir}/sweep"],
        flags: &[
            ("--set", SETS),
            (
                "--vary",
                &[
                    "mu=0.3,0.4",
                    "mu=0.5:0.3:0.1",
                    "mu=0.3:0.5:0",
                    "mu=0.3:0.5:-0.1",
                    "mu=nan,0.4",
                    "mu=",
                    "mu",
                    "no.such=1,2",
                    "sleeper.k_v=-1,1e6",
                    "vehicle.creep=1,2",
                    "mu=0:1e9:1e-9",
                    "name=1,2",
                ],
            ),
            ("--shard", &["1/2", "0/2", "3/2", "a/b", "1/0", "-1/2", "1/", "2/2"]),
            ("--band", BANDS),
            ("--zeta", ZETAS),
            ("--out", &BAD_PATHS),
        ],
    },
    CommandCase {
        base: &["threshold", "--range", "0:0.5", "--band", "20:400"],
        flags: &[
            ("--set", SETS),
            (
                "--param",
                &[
                    "mu",
                    "friction.mu",
                    "sleeper.c_v",
                    "name",
                    "no.such",
                    "vehicle.creep",
                    "mesh.wheel_circumferential_divisions",
                ],
            ),
            ("--range", &["0:0.5", "0.5:0", "0.2:0.5", "0.3:0.3", "nan:0.5", "-1:0.5", "0:1e9", "a:b", "0.2"]),
            ("--tolerance", &["0", "-1", "nan", "inf", "1e-300", "abc"]),
            ("--band", BANDS),
        ],
    },
    CommandCase {
        base: &["statics"],
        flags: &[
            ("--set", SETS),
            ("--mu-range", &["0:1", "1:0", "nan:1", "0:inf", "-1:2", "a:b", "0.5:0.5"]),
            ("--steps", &["0", "1", "2", "-1", "1000000000000", "abc"]),
        ],
    },
    CommandCase {
        base: &[
            "export",
            "--most-unstable",
            "--band",
            "20:400",
            "--frames",
            "2",
            "--size",
            "64x48",
            "--out",
            "{dir}/frames",
        ],
        flags: &[
            ("--set", SETS),
            ("--frames", &["0", "1", "-1", "abc"]),
            ("--size", &["0x0", "1x1", "64x0", "100000x100000", "64x", "abc", "-64x48"]),
            ("--scale", &["0", "-1", "nan", "inf", "1e300"]),
            ("--msaa", &["1", "4", "3", "0", "16"]),
            ("--view", &["side", "end", "track", "contact-left", "bogus"]),
            ("--gif", &BAD_PATHS),
            ("--out", &BAD_PATHS),
        ],
    },
    CommandCase {
        base: &["export-vtu", "--band", "20:400", "--out", "{dir}/vtu"],
        flags: &[("--set", SETS), ("--modes", &["unstable", "all", "some"]), ("--band", BANDS), ("--out", &BAD_PATHS)],
    },
    CommandCase {
        base: &["export-inp", "--set", "track.rail_beam=timoshenko", "--out", "{dir}/model.inp"],
        flags: &[("--set", SETS), ("--modes", &["0", "1", "-1", "1000000000000", "abc"]), ("--out", &BAD_PATHS)],
    },
];

/// The text an error about a mutated flag must contain: the flag, or for
/// `--set`, the key (an override that is not key=value: the argument).
fn flag_names(flag: &str, value: &str) -> Vec<String> {
    let mut names = vec![flag.to_string()];
    if flag == "--set" {
        let key = value.split('=').next().unwrap_or(value);
        names.extend([format!("`{key}`"), format!("`{value}`"), key.to_string()]);
        names.extend(CONSEQUENCES.iter().map(|s| s.to_string()));
    }
    if flag == "--vary" || flag == "--param" {
        names.push(value.split('=').next().unwrap_or(value).to_string());
    }
    names
}

/// Each command's valid arguments on the coarse model with one flag's value
/// mutated: the error, when there is one, names the flag, key or path.
#[test]
fn mutated_arguments_fail_in_one_line_naming_the_argument() {
    let mutation = (0..COMMANDS.len()).prop_flat_map(|c| {
        let flags = COMMANDS[c].flags;
        (Just(c), 0..flags.len()).prop_flat_map(move |(c, f)| (Just(c), Just(f), select(flags[f].1.to_vec())))
    });
    fuzz("arguments", 160, 17, mutation, |case, (c, f, value)| {
        let dir = case_dir("args", case);
        let out = dir.join("out");
        std::fs::create_dir_all(&out).unwrap();
        let place = |s: &str| s.replace("{dir}", out.to_str().unwrap());
        let command = &COMMANDS[c];
        let flag = command.flags[f].0;
        let mut args = coarse_command(command.base[0]);
        // The base's flags, the mutated one replaced (or added: `--set` repeats).
        let mut base = command.base[1..].iter();
        while let Some(arg) = base.next() {
            let takes_value = base.as_slice().first().is_some_and(|next| !next.starts_with("--"));
            let value = if takes_value { base.next().map(|v| place(v)) } else { None };
            if *arg != flag || flag == "--set" {
                args.push(arg.to_string());
                args.extend(value);
            }
        }
        // `--flag=value`: a value that starts with '-' (`-inf`) is the flag's.
        args.push(format!("{flag}={}", place(value)));
        let mut names = flag_names(flag, value);
        names.push(place(value));
        let verdict = check(&args, &out, &names);
        std::fs::remove_dir_all(&dir).unwrap();
        verdict
    });
}

/// A `solve --json` file truncated, with a byte overwritten, or with a field
/// of the wrong type, given to `export --json`: an error names the file.
#[test]
fn corrupt_solution_json_fails_in_one_line_naming_the_file() {
    let dir = case_dir("json", 0);
    let good = dir.join("solution.json");
    let mut args = coarse_command("solve");
    args.extend(["--band".into(), "20:400".into(), "--json".into(), good.to_str().unwrap().into()]);
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let solved = railmodes(&refs);
    assert!(solved.status.success(), "{}", String::from_utf8_lossy(&solved.stderr));
    let bytes = std::fs::read(&good).unwrap();
    let corruption = prop_oneof![
        (0..bytes.len()).prop_map(|at| (at, None)),
        (0..bytes.len(), select(b"{}[]\",:x0-".to_vec())).prop_map(|(at, b)| (at, Some(b))),
    ];
    fuzz("solution json", 32, 23, corruption, |case, (at, byte)| {
        let case_out = dir.join(format!("frames-{case}"));
        std::fs::create_dir_all(&case_out).unwrap();
        let corrupt = match byte {
            None => bytes[..at].to_vec(),
            Some(b) => {
                let mut copy = bytes.clone();
                copy[at] = b;
                copy
            }
        };
        let path = dir.join(format!("corrupt-{case}.json"));
        std::fs::write(&path, corrupt).unwrap();
        let path = path.to_str().unwrap().to_string();
        let args: Vec<String> = [
            "export",
            "--json",
            &path,
            "--mode",
            "1",
            "--frames",
            "1",
            "--size",
            "48x32",
            "--out",
            case_out.to_str().unwrap(),
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let verdict = check(&args, &case_out, &[path.clone(), "--mode".into()]);
        let _ = std::fs::remove_dir_all(&case_out);
        verdict
    });
    std::fs::remove_dir_all(&dir).unwrap();
}
