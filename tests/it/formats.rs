//! docs/formats.md against what the commands write, and the ParaView export
//! read back.
//!
//! The documentation is the list: every section of docs/formats.md titled
//! `` `COMMAND --OPTION ARG` `` with a table of names (first column headed
//! `column`, `field` or `array`) is an output to check. Each documented
//! command runs once on a coarse model, with all its documented options, and
//! the names each output holds are compared both ways with its tables: CSV
//! headers, JSON field paths, VTU array names; an option ending in `csv` or
//! `json` gets a file of that type, any other a directory, whose `.csv`,
//! `.json` and `.vtu` files are read. A new section (e.g. a sweep's CSV) is
//! picked up as it is written; if its command needs more arguments than a
//! scenario, add them to `COMMAND_ARGS`.
//!
//! The VTU is read back with vtkio (an independent XML reader; ParaView's
//! Python `vtk` is not installed here) and its fields compared with the mode
//! shapes of `solve --json`; its solid cells are checked against VTK's own
//! face and edge tables (vtkHexahedron.cxx, vtkWedge.cxx,
//! vtkQuadraticHexahedron.cxx, vtkQuadraticWedge.cxx).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;

use serde_json::Value;
use vtkio::model::{Attribute, CellType, DataSet, Piece, UnstructuredGridPiece, VertexNumbers, Vtk};

const SCENARIO: &str = "assets/curved-r300.toml";
/// The same scenario on a coarse model: every field is written, in seconds.
const COARSE: [&str; 5] = [
    "track.rail_length=6",
    "mesh.rail_element_length=0.1",
    "mesh.wheel_circumferential_divisions=8",
    "mesh.wheel_element_size=0.08",
    "analysis.cutoff_hz=1000",
];
/// What a command needs besides the scenario and its outputs so that every
/// documented field is written: shapes for the modes, a band that holds
/// modes. `solve`'s band holds `export-vtu`'s, so that every exported mode
/// has its shape in the JSON.
const COMMAND_ARGS: &[(&str, &[&str])] = &[
    ("modes", &[]),
    ("solve", &["--band", "20:800", "--shapes", "all"]),
    ("export-vtu", &["--band", "480:540", "--modes", "all"]),
    ("sweep", &["--band", "20:800", "--vary", "mu=0.3,0.4", "--quiet"]),
];
const VTU_BAND: (f64, f64) = (480.0, 540.0);

/// One documented output: its section title and the names of its tables.
#[derive(Debug)]
struct Documented {
    title: String,
    command: String,
    option: String,
    names: BTreeSet<String>,
}

/// The sections of docs/formats.md that document an output with a table of names.
fn documented_outputs() -> Vec<Documented> {
    let path = format!("{}/docs/formats.md", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"));
    let mut out: Vec<Documented> = Vec::new();
    let mut current: Option<Documented> = None;
    let mut in_names_table = false;
    let mut previous_was_table = false;
    for line in text.lines() {
        let line = line.trim();
        if let Some(heading) = line.strip_prefix("## ") {
            out.extend(current.take().filter(|d| !d.names.is_empty()));
            current = heading.strip_prefix('`').and_then(|h| h.strip_suffix('`')).and_then(|title| {
                let mut words = title.split_whitespace();
                let command = words.next()?.to_string();
                let option = words.find(|w| w.starts_with("--"))?.to_string();
                Some(Documented { title: title.to_string(), command, option, names: BTreeSet::new() })
            });
            previous_was_table = false;
            continue;
        }
        let is_table = line.starts_with('|');
        if is_table && !previous_was_table {
            in_names_table = matches!(first_cell(line).as_str(), "column" | "field" | "array");
        } else if is_table && in_names_table && !line.starts_with("|---") {
            if let Some(section) = current.as_mut() {
                section.names.extend(backticked(&first_cell(line)));
            }
        }
        previous_was_table = is_table;
    }
    out.extend(current.filter(|d| !d.names.is_empty()));
    out
}

/// The first cell of a markdown table row (`\|` is a literal bar).
fn first_cell(row: &str) -> String {
    let body = row.trim_start_matches('|');
    let mut cell = String::new();
    let mut chars = body.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => cell.push(chars.next().unwrap()),
            '|' => break,
            _ => cell.push(c),
        }
    }
    cell.trim().to_string()
}

/// The `code spans` of a cell.
fn backticked(cell: &str) -> Vec<String> {
    cell.split('`').skip(1).step_by(2).map(str::to_string).collect()
}

/// Where a command's documented option writes: a file for `--csv`/`--json`
/// style options, a directory otherwise.
fn output_path(dir: &Path, command: &str, option: &str) -> PathBuf {
    let stem = format!("{command}{option}");
    match ["csv", "json"].into_iter().find(|ext| option.ends_with(ext)) {
        Some(ext) => dir.join(format!("{stem}.{ext}")),
        None => dir.join(stem),
    }
}

struct Outputs {
    documented: Vec<Documented>,
    /// (command, option) → where it wrote.
    paths: BTreeMap<(String, String), PathBuf>,
}

impl Outputs {
    fn path(&self, command: &str, option: &str) -> &Path {
        self.paths
            .get(&(command.to_string(), option.to_string()))
            .unwrap_or_else(|| panic!("docs/formats.md documents no `{command} {option}` output"))
    }
}

/// Runs every documented command once (in parallel), each with all its
/// documented outputs.
fn outputs() -> &'static Outputs {
    static OUTPUTS: OnceLock<Outputs> = OnceLock::new();
    OUTPUTS.get_or_init(|| {
        let documented = documented_outputs();
        // A fixed place, cleared on each run: the outputs stay for a look after a failure.
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("formats");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let mut by_command: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for d in &documented {
            by_command.entry(&d.command).or_default().push(&d.option);
        }
        for (command, _) in COMMAND_ARGS {
            assert!(by_command.contains_key(command), "docs/formats.md documents no output of `{command}`");
        }
        let mut paths = BTreeMap::new();
        let mut running: Vec<(String, Child)> = Vec::new();
        for (command, options) in &by_command {
            let mut args: Vec<String> = vec![command.to_string(), "--scenario".into(), SCENARIO.into()];
            args.extend(COARSE.iter().flat_map(|s| ["--set".to_string(), s.to_string()]));
            let extra = COMMAND_ARGS.iter().find(|(c, _)| c == command).map_or(&[][..], |(_, a)| a);
            args.extend(extra.iter().map(|s| s.to_string()));
            for option in options {
                let path = output_path(&dir, command, option);
                args.extend([option.to_string(), path.display().to_string()]);
                paths.insert((command.to_string(), option.to_string()), path);
            }
            let child = Command::new(env!("CARGO_BIN_EXE_railmodes"))
                .args(&args)
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            running.push((args.join(" "), child));
        }
        for (line, child) in running {
            let out = child.wait_with_output().unwrap();
            assert!(out.status.success(), "railmodes {line} failed: {}", String::from_utf8_lossy(&out.stderr));
        }
        Outputs { documented, paths }
    })
}

/// JSON field paths (`a.b`, `a[].b`); arrays of non-objects are leaves.
fn json_paths(value: &Value, prefix: &str, out: &mut BTreeSet<String>) {
    match value {
        Value::Object(map) => {
            for (key, v) in map {
                json_paths(v, &if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") }, out);
            }
        }
        Value::Array(items) if !items.is_empty() && items.iter().all(Value::is_object) => {
            for item in items {
                json_paths(item, &format!("{prefix}[]"), out);
            }
        }
        _ => {
            out.insert(prefix.to_string());
        }
    }
}

/// A written path below a documented field that has no documented
/// sub-fields counts as that field (its value is documented as a whole).
fn as_documented(path: &str, documented: &BTreeSet<String>) -> String {
    let below = |p: &str, q: &str| q.starts_with(&format!("{p}.")) || q.starts_with(&format!("{p}[]"));
    documented
        .iter()
        .find(|p| below(p, path) && !documented.iter().any(|q| below(p, q)))
        .cloned()
        .unwrap_or_else(|| path.to_string())
}

/// The `Name`s of a VTU's data arrays (point, cell and field data; the
/// cells' own `connectivity`, `offsets`, `types` left out).
fn vtu_array_names(path: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let (before, rest) = text.split_once("<Cells>").unwrap_or_else(|| panic!("{}: no <Cells>", path.display()));
    let after = rest.split_once("</Cells>").map_or("", |(_, a)| a);
    [before, after]
        .iter()
        .flat_map(|part| part.split("Name=\"").skip(1).map(|s| s.split('"').next().unwrap().to_string()))
        .collect()
}

/// The names an output holds, read by file type.
fn written_names(path: &Path, documented: &BTreeSet<String>) -> BTreeSet<String> {
    let files: Vec<PathBuf> = if path.is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(path).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        files
    } else {
        vec![path.to_path_buf()]
    };
    let mut names = BTreeSet::new();
    for file in files {
        match file.extension().and_then(|e| e.to_str()) {
            Some("csv") => {
                let text = std::fs::read_to_string(&file).unwrap();
                names.extend(text.lines().next().unwrap_or("").split(',').map(str::to_string));
            }
            Some("json") => {
                let value: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
                let mut paths = BTreeSet::new();
                json_paths(&value, "", &mut paths);
                names.extend(paths.iter().map(|p| as_documented(p, documented)));
            }
            Some("vtu") => names.extend(vtu_array_names(&file)),
            _ => {}
        }
    }
    names
}

#[test]
fn documented_field_names_are_the_written_ones() {
    let outputs = outputs();
    let mut failures = Vec::new();
    for d in &outputs.documented {
        let written = written_names(outputs.path(&d.command, &d.option), &d.names);
        let undocumented: Vec<_> = written.difference(&d.names).collect();
        let unwritten: Vec<_> = d.names.difference(&written).collect();
        if !undocumented.is_empty() {
            failures.push(format!("`{}` writes names docs/formats.md does not list: {undocumented:?}", d.title));
        }
        if !unwritten.is_empty() {
            failures.push(format!("`{}`: docs/formats.md lists names it does not write: {unwritten:?}", d.title));
        }
        println!("{}: {} names agree", d.title, d.names.len());
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn read_json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn read_vtu(path: &Path) -> UnstructuredGridPiece {
    let vtk = Vtk::import(path).unwrap_or_else(|e| panic!("vtkio cannot read {}: {e}", path.display()));
    match vtk.data {
        DataSet::UnstructuredGrid { mut pieces, .. } if pieces.len() == 1 => match pieces.remove(0) {
            Piece::Inline(piece) => *piece,
            other => panic!("{}: piece not inline: {other:?}", path.display()),
        },
        _ => panic!("{}: not one unstructured grid piece", path.display()),
    }
}

fn point_array(piece: &UnstructuredGridPiece, name: &str) -> Vec<f64> {
    piece
        .data
        .point
        .iter()
        .find_map(|a| match a {
            Attribute::DataArray(d) if d.name == name => d.data.clone().cast_into::<f64>(),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no point array {name}"))
}

/// A one-value field data array (vtkio does not read field data).
fn field_value(path: &Path, name: &str) -> f64 {
    let text = std::fs::read_to_string(path).unwrap();
    let field_data = text.split_once("<FieldData>").and_then(|(_, r)| r.split_once("</FieldData>")).unwrap().0;
    let array = field_data.split_once(&format!("Name=\"{name}\"")).unwrap_or_else(|| panic!("no field {name}")).1;
    array.split_once('>').unwrap().1.split_once('<').unwrap().0.trim().parse().unwrap()
}

fn cells(piece: &UnstructuredGridPiece) -> Vec<(CellType, Vec<usize>)> {
    let VertexNumbers::XML { connectivity, offsets } = &piece.cells.cell_verts else {
        panic!("legacy cell numbering in an XML file");
    };
    let mut start = 0;
    piece
        .cells
        .types
        .iter()
        .zip(offsets)
        .map(|(&t, &end)| {
            let nodes = connectivity[start..end as usize].iter().map(|&n| n as usize).collect();
            start = end as usize;
            (t, nodes)
        })
        .collect()
}

/// The exported mode files, in the collection's order.
fn series(dir: &Path) -> Vec<PathBuf> {
    let pvd = std::fs::read_to_string(dir.join("modes.pvd")).unwrap();
    pvd.split("file=\"").skip(1).map(|s| dir.join(s.split('"').next().unwrap())).collect()
}

/// Every exported mode against `solve --json` of the same model: the mode
/// of the same frequency, its shape_re/shape_im at every model node equal
/// to phi_re/phi_im at the same point; |φ| and the phases from them; the
/// grid's size against `modes --json`'s counts.
#[test]
fn vtu_fields_are_the_solved_mode_shapes() {
    let outputs = outputs();
    let solution = read_json(outputs.path("solve", "--json"));
    let counts = read_json(outputs.path("modes", "--json"))["counts"].clone();
    let dir = outputs.path("export-vtu", "--out");
    let files = series(dir);
    let in_band = solution["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| (VTU_BAND.0..=VTU_BAND.1).contains(&e["frequency_hz"].as_f64().unwrap()))
        .count();
    assert!(in_band > 0, "no mode in {VTU_BAND:?} Hz to compare");
    assert_eq!(files.len(), in_band, "mode files in the collection vs eigenvalues of solve in the band");

    let geometry = &solution["geometry"];
    let positions = geometry["positions"].as_array().unwrap();
    let first_dof: Vec<usize> =
        geometry["first_dof"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as usize).collect();
    let count = |key: &str| counts[key].as_u64().unwrap() as usize;
    let mut previous = (0.0, f64::NEG_INFINITY);
    let mut largest_difference: f64 = 0.0;
    for (k, file) in files.iter().enumerate() {
        let piece = read_vtu(file);
        let cells = cells(&piece);
        let of_type = |t: CellType| cells.iter().filter(|(c, _)| *c == t).count();
        assert_eq!(of_type(CellType::QuadraticHexahedron), count("hex20"));
        assert_eq!(of_type(CellType::QuadraticWedge), count("wedge15"));
        assert_eq!(of_type(CellType::Line), count("beams") + count("ground_springs"));
        assert_eq!(cells.len(), count("hex20") + count("wedge15") + count("beams") + count("ground_springs"));
        let points = piece.points.clone().cast_into::<f64>().unwrap();
        assert!(points.len() / 3 > count("nodes"), "the springs' points follow the nodes");
        for (i, p) in positions.iter().enumerate() {
            for c in 0..3 {
                // (serde_json may read a float one unit in the last place off.)
                assert!((points[3 * i + c] - p[c].as_f64().unwrap()).abs() < 1e-12, "point {i} is not node {i}");
            }
        }

        assert_eq!(field_value(file, "mode"), (k + 1) as f64);
        let (f, zeta) = (field_value(file, "frequency_hz"), field_value(file, "damping_ratio"));
        // Friction pairs modes of one frequency (ζ and −ζ), the growing one first.
        assert!((f, zeta) > previous, "{}: the series is not by rising frequency, then ζ", file.display());
        previous = (f, zeta);
        let same = |m: &&Value| {
            let (g, z) = (m["frequency_hz"].as_f64().unwrap(), m["damping_ratio"].as_f64().unwrap());
            (g - f).abs() < 1e-9 * f && (z - zeta).abs() <= 1e-9 * zeta.abs()
        };
        let (re, im) = (point_array(&piece, "phi_re"), point_array(&piece, "phi_im"));
        let (abs, phase) = (point_array(&piece, "phi_abs"), point_array(&piece, "phi_phase_deg"));
        // Of a repeated eigenvalue (the two rails' own modes, untouched by
        // the wheelset, come in identical pairs) either shape may come first.
        let difference = solution["modes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(same)
            .map(|mode| {
                let shape = |key: &str| -> Vec<f64> {
                    mode[key].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
                };
                let (shape_re, shape_im) = (shape("shape_re"), shape("shape_im"));
                let mut largest: f64 = 0.0;
                for (node, &d) in first_dof.iter().enumerate() {
                    for c in 0..3 {
                        let i = 3 * node + c;
                        largest = largest.max((re[i] - shape_re[d + c]).abs()).max((im[i] - shape_im[d + c]).abs());
                    }
                }
                largest
            })
            .min_by(f64::total_cmp)
            .unwrap_or_else(|| panic!("{}: no mode of {f} Hz, zeta {zeta} in solve --json", file.display()));
        largest_difference = largest_difference.max(difference);
        // |φ| and the phases follow from the file's own Re φ, Im φ at every point.
        for (point, &modulus) in abs.iter().enumerate() {
            let i = 3 * point;
            let norm2: f64 = (i..i + 3).map(|j| re[j] * re[j] + im[j] * im[j]).sum();
            assert!((modulus - norm2.sqrt()).abs() < 1e-12, "|phi| at point {point}");
            for j in i..i + 3 {
                assert!((phase[j] - im[j].atan2(re[j]).to_degrees()).abs() < 1e-9, "phase at point {point}");
            }
        }
    }
    println!("{} modes, largest |VTU - JSON| of a shape component {largest_difference:e}", files.len());
    // Shapes are normalised to a largest component of 1: both files hold the
    // same solve's numbers, up to the rounding of separate runs.
    assert!(largest_difference < 1e-9, "VTU and JSON shapes differ by {largest_difference:e}");
}

/// VTK's corner face tables of the hexahedron and the wedge (faces outward
/// by the right-hand rule) and the quadratic cells' edge tables (corner,
/// corner, mid-edge node), from VTK's sources.
const VTK_HEX_FACES: [&[usize]; 6] =
    [&[0, 4, 7, 3], &[1, 2, 6, 5], &[0, 1, 5, 4], &[3, 7, 6, 2], &[0, 3, 2, 1], &[4, 5, 6, 7]];
const VTK_WEDGE_FACES: [&[usize]; 5] = [&[0, 1, 2], &[3, 5, 4], &[0, 3, 4, 1], &[1, 4, 5, 2], &[2, 5, 3, 0]];
const VTK_HEX_EDGES: [[usize; 3]; 12] = [
    [0, 1, 8],
    [1, 2, 9],
    [2, 3, 10],
    [3, 0, 11],
    [4, 5, 12],
    [5, 6, 13],
    [6, 7, 14],
    [7, 4, 15],
    [0, 4, 16],
    [1, 5, 17],
    [2, 6, 18],
    [3, 7, 19],
];
const VTK_WEDGE_EDGES: [[usize; 3]; 9] =
    [[0, 1, 6], [1, 2, 7], [2, 0, 8], [3, 4, 9], [4, 5, 10], [5, 3, 11], [0, 3, 12], [1, 4, 13], [2, 5, 14]];

/// Every solid cell of mesh.vtu as VTK reads it: each face of VTK's table
/// points out of the cell (a C3D15 wedge written in its own node order fails
/// this: VTK's wedge is the mirror numbering); each mid-edge node lies across
/// the middle of its edge, and every cell that holds it puts it on the same
/// two corners (the wedges agree with the hexahedra they adjoin).
#[test]
fn vtu_solid_cells_fit_vtk_face_and_edge_tables() {
    let dir = outputs().path("export-vtu", "--out");
    let piece = read_vtu(&dir.join("mesh.vtu"));
    let xyz = piece.points.clone().cast_into::<f64>().unwrap();
    let point = |i: usize| glam::DVec3::new(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    let mut edge_of: BTreeMap<usize, (usize, usize)> = BTreeMap::new();
    let mut checked = [0, 0];
    for (kind, nodes) in cells(&piece) {
        let (faces, edges, corners): (&[&[usize]], &[[usize; 3]], usize) = match kind {
            CellType::QuadraticHexahedron => (&VTK_HEX_FACES, &VTK_HEX_EDGES, 8),
            CellType::QuadraticWedge => (&VTK_WEDGE_FACES, &VTK_WEDGE_EDGES, 6),
            _ => continue,
        };
        let centre = (0..corners).map(|i| point(nodes[i])).sum::<glam::DVec3>() / corners as f64;
        for face in faces {
            let p: Vec<glam::DVec3> = face.iter().map(|&i| point(nodes[i])).collect();
            // Newell's normal of the (possibly warped) corner polygon.
            let normal: glam::DVec3 = (0..p.len()).map(|i| p[i].cross(p[(i + 1) % p.len()])).sum();
            let face_centre = p.iter().sum::<glam::DVec3>() / p.len() as f64;
            assert!(normal.dot(face_centre - centre) > 0.0, "{kind:?} {nodes:?}: VTK face {face:?} points inwards");
        }
        for &[a, b, mid] in edges {
            let (a, b, mid) = (nodes[a], nodes[b], nodes[mid]);
            let chord = point(b) - point(a);
            let t = (point(mid) - point(a)).dot(chord) / chord.length_squared();
            assert!(
                (0.25..0.75).contains(&t),
                "{kind:?} {nodes:?}: node {mid} is not across the middle of edge {a}-{b}"
            );
            let corners = (a.min(b), a.max(b));
            let known = *edge_of.entry(mid).or_insert(corners);
            assert_eq!(known, corners, "{kind:?} {nodes:?}: mid-edge node {mid} on two different edges");
        }
        checked[usize::from(kind == CellType::QuadraticWedge)] += 1;
    }
    assert!(checked[0] > 0 && checked[1] > 0, "hexahedra and wedges checked: {checked:?}");
}

/// A bad `--out` is one line on stderr before any solve, and nothing is
/// written: a directory that already holds files is not mixed into.
#[test]
fn export_vtu_checks_its_output_directory_before_solving() {
    let busy = Path::new(env!("CARGO_TARGET_TMPDIR")).join("formats-busy");
    std::fs::create_dir_all(&busy).unwrap();
    std::fs::write(busy.join("keep.txt"), "not ours").unwrap();
    for (out, needle) in
        [(busy.clone(), "the directory is not empty"), (PathBuf::from("/nonexistent-dir/vtu"), "cannot write")]
    {
        let run = Command::new(env!("CARGO_BIN_EXE_railmodes"))
            .args(["export-vtu", "--scenario", SCENARIO, "--out"])
            .arg(&out)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(1), "{}: {stderr}", out.display());
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(needle), "expected `{needle}` in: {stderr}");
        assert!(run.stdout.is_empty(), "it solved before failing");
    }
    assert_eq!(std::fs::read_dir(&busy).unwrap().count(), 1);
    assert!(!Path::new("/nonexistent-dir").exists());
}
