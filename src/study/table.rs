//! `DIR/modes.csv`: one row per parameter set and mode in the band.
//!
//! | column | meaning |
//! |---|---|
//! | `combination` | position of the parameter set in the whole sweep (all shards), from 0; the last `--vary` varies fastest |
//! | *one column per `--vary`* | the key's value, the column named by its dotted scenario key (`mu` is written `friction.mu`), in `--vary` order |
//! | `mu` | friction coefficient the solve used (`friction.mu`, or the friction–velocity law at the sliding speed) |
//! | `slope` | dμ/dV at the sliding speed the solve used, s/m (0 with constant friction) |
//! | `mode` | index of the mode within its parameter set, by ascending frequency, from 0 |
//! | `frequency_hz` | f = Im λ / 2π, Hz |
//! | `damping_ratio` | ζ = −2 Re λ / \|Im λ\| (negative: the mode grows) |
//! | `real`, `imag` | Re λ, Im λ, rad/s |
//! | `wavelength_m` | corrugation wavelength v / f, m |
//! | `high_rail_share`, `low_rail_share`, `wheelset_share` | share of the mode's kinetic energy in each body (sum 1) |
//! | `unstable` | `true` when ζ is below `--zeta` (default −0.001) |
//! | `mode_id` | the tracked mode: among the rows that share the values of all keys but the last `--vary`, the same `mode_id` is one mode followed along that key (by MAC between neighbouring steps on the same normal modes, by frequency across steps with new normal modes); empty in a file left by a killed run |
//!
//! Numbers are written in Rust's shortest round-trip form (`0.3`,
//! `30000000.0`, `3.8e-6`), so the file reads back to the same bits. Rows
//! are sorted by `combination`, then `mode`, except in the file a run that
//! was killed leaves behind: there they stand in the order the solves
//! finished, each parameter set whole (`railmodes merge` on that file sorts
//! it). A sweep interrupted by one Ctrl-C finishes the solves in progress
//! and writes the sorted, tracked table of what it finished.

use crate::solver::model::EnergyShares;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::sync::Mutex;

use crate::output::{write_atomic, OutputError};
use crate::solver::analysis::stability::ComplexEigenvalue;

/// The columns before the varied keys.
pub const LEADING_COLUMNS: [&str; 1] = ["combination"];
/// The columns after the varied keys.
pub const TRAILING_COLUMNS: [&str; 13] = [
    "mu",
    "slope",
    "mode",
    "frequency_hz",
    "damping_ratio",
    "real",
    "imag",
    "wavelength_m",
    "high_rail_share",
    "low_rail_share",
    "wheelset_share",
    "unstable",
    "mode_id",
];

/// One row of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub combination: usize,
    /// The varied keys' values, in header order.
    pub values: Vec<f64>,
    pub mu: f64,
    pub slope: f64,
    pub mode: usize,
    pub eigenvalue: ComplexEigenvalue,
    /// Kinetic energy shares [high rail, low rail, wheelset].
    pub location: Option<EnergyShares>,
    pub unstable: bool,
    pub mode_id: Option<usize>,
}

#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("{path}: {cause}")]
    Read { path: String, cause: String },
    #[error("{path} line {line}: {cause}")]
    Parse { path: String, line: usize, cause: String },
    #[error("{path}: its varied keys ({found}) differ from those of {first} ({expected}); only shards of one sweep can be merged")]
    KeysDiffer { path: String, found: String, first: String, expected: String },
    #[error("parameter set {combination} is in both {first} and {second}")]
    Overlap { combination: usize, first: String, second: String },
    #[error("{0}")]
    Output(#[from] OutputError),
}

/// The header line for these varied keys.
pub fn header(keys: &[String]) -> String {
    let names: Vec<&str> =
        LEADING_COLUMNS.iter().copied().chain(keys.iter().map(String::as_str)).chain(TRAILING_COLUMNS).collect();
    names.join(",")
}

/// The varied keys of a header line, or why it is not a sweep table's.
pub fn keys_of_header(line: &str) -> Result<Vec<String>, String> {
    let names: Vec<&str> = line.trim_end().split(',').collect();
    let (lead, trail) = (LEADING_COLUMNS.len(), TRAILING_COLUMNS.len());
    let ok = names.len() > lead + trail
        && names[..lead] == LEADING_COLUMNS
        && names[names.len() - trail..] == TRAILING_COLUMNS
        && names[lead..names.len() - trail].iter().all(|k| k.contains('.'));
    if !ok {
        return Err(format!(
            "not a sweep table header (expected {}): `{}`",
            header(&["KEY...".into()]),
            line.trim_end()
        ));
    }
    Ok(names[lead..names.len() - trail].iter().map(|s| s.to_string()).collect())
}

impl Row {
    /// The row as one CSV line with its newline.
    pub fn line(&self) -> String {
        let mut s = self.combination.to_string();
        for v in &self.values {
            let _ = write!(s, ",{v:?}");
        }
        let e = &self.eigenvalue;
        let _ = write!(
            s,
            ",{:?},{:?},{},{:?},{:?},{:?},{:?},{:?}",
            self.mu, self.slope, self.mode, e.frequency_hz, e.damping_ratio, e.real, e.imag, e.wavelength
        );
        match self.location {
            Some(EnergyShares { high_rail: h, low_rail: l, wheelset: w }) => {
                let _ = write!(s, ",{h:?},{l:?},{w:?}");
            }
            None => s.push_str(",,,"),
        }
        let _ = write!(s, ",{},", self.unstable);
        if let Some(id) = self.mode_id {
            let _ = write!(s, "{id}");
        }
        s.push('\n');
        s
    }

    /// Reads a line written by [`Row::line`] for `keys` varied keys.
    pub fn parse(line: &str, keys: usize) -> Result<Row, String> {
        let fields: Vec<&str> = line.trim_end_matches(['\n', '\r']).split(',').collect();
        let expected = LEADING_COLUMNS.len() + keys + TRAILING_COLUMNS.len();
        if fields.len() != expected {
            return Err(format!("{} fields, the header has {expected}", fields.len()));
        }
        let column = |i: usize| -> &str {
            match i.checked_sub(LEADING_COLUMNS.len() + keys) {
                Some(t) => TRAILING_COLUMNS[t],
                None => "a varied key",
            }
        };
        let real = |i: usize| {
            fields[i].parse::<f64>().map_err(|_| format!("`{}` in {} is not a number", fields[i], column(i)))
        };
        let whole = |i: usize| {
            fields[i].parse::<usize>().map_err(|_| format!("`{}` in {} is not an index", fields[i], column(i)))
        };
        let t = 1 + keys;
        let location = if fields[t + 8].is_empty() && fields[t + 9].is_empty() && fields[t + 10].is_empty() {
            None
        } else {
            Some(EnergyShares { high_rail: real(t + 8)?, low_rail: real(t + 9)?, wheelset: real(t + 10)? })
        };
        Ok(Row {
            combination: fields[0].parse().map_err(|_| format!("`{}` in combination is not an index", fields[0]))?,
            values: (1..t).map(real).collect::<Result<_, _>>()?,
            mu: real(t)?,
            slope: real(t + 1)?,
            mode: whole(t + 2)?,
            eigenvalue: ComplexEigenvalue {
                frequency_hz: real(t + 3)?,
                damping_ratio: real(t + 4)?,
                real: real(t + 5)?,
                imag: real(t + 6)?,
                wavelength: real(t + 7)?,
            },
            location,
            unstable: fields[t + 11]
                .parse()
                .map_err(|_| format!("`{}` in unstable is not true/false", fields[t + 11]))?,
            mode_id: if fields[t + 12].is_empty() { None } else { Some(whole(t + 12)?) },
        })
    }
}

/// A table read back from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub keys: Vec<String>,
    pub rows: Vec<Row>,
}

impl Table {
    pub fn read(path: &Path) -> Result<Table, TableError> {
        let name = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|e| TableError::Read { path: name.clone(), cause: e.to_string() })?;
        let mut lines = text.lines();
        let first = lines.next().ok_or_else(|| TableError::Read { path: name.clone(), cause: "empty file".into() })?;
        let keys = keys_of_header(first).map_err(|cause| TableError::Parse { path: name.clone(), line: 1, cause })?;
        let rows = lines
            .enumerate()
            .map(|(i, l)| {
                Row::parse(l, keys.len()).map_err(|cause| TableError::Parse { path: name.clone(), line: i + 2, cause })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Table { keys, rows })
    }

    /// Sorts the rows by combination, then mode.
    pub fn sort(&mut self) {
        self.rows.sort_by_key(|r| (r.combination, r.mode));
    }

    /// Writes the table atomically.
    pub fn write(&self, path: &Path) -> Result<(), TableError> {
        write_atomic(path, |w| {
            writeln!(w, "{}", header(&self.keys))?;
            for row in &self.rows {
                w.write_all(row.line().as_bytes())?;
            }
            Ok(())
        })?;
        Ok(())
    }
}

/// The tables of a sweep's shards joined, in combination order. They must
/// vary the same keys, and no parameter set may be in two of them.
pub fn merge(paths: &[&Path]) -> Result<Table, TableError> {
    let mut merged: Option<Table> = None;
    let mut owner: HashMap<usize, usize> = HashMap::new();
    for (i, path) in paths.iter().enumerate() {
        let table = Table::read(path)?;
        for row in &table.rows {
            let first = *owner.entry(row.combination).or_insert(i);
            if first != i {
                return Err(TableError::Overlap {
                    combination: row.combination,
                    first: paths[first].display().to_string(),
                    second: path.display().to_string(),
                });
            }
        }
        match &mut merged {
            None => merged = Some(table),
            Some(m) if m.keys == table.keys => m.rows.extend(table.rows),
            Some(m) => {
                return Err(TableError::KeysDiffer {
                    path: path.display().to_string(),
                    found: table.keys.join(", "),
                    first: paths[0].display().to_string(),
                    expected: m.keys.join(", "),
                })
            }
        }
    }
    let mut merged = merged.ok_or_else(|| TableError::Read { path: "merge".into(), cause: "no table given".into() })?;
    merged.sort();
    Ok(merged)
}

/// The table while a sweep runs: each finished parameter set is appended
/// whole and flushed, so a run stopped at any moment leaves complete lines.
pub struct RowStream {
    file: Mutex<BufWriter<File>>,
}

impl RowStream {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path, keys: &[String]) -> std::io::Result<RowStream> {
        let mut file = BufWriter::new(File::create(path)?);
        writeln!(file, "{}", header(keys))?;
        file.flush()?;
        Ok(RowStream { file: Mutex::new(file) })
    }

    /// Appends the rows of one parameter set in one write.
    pub fn append(&self, rows: &[Row]) -> std::io::Result<()> {
        let text: String = rows.iter().map(Row::line).collect();
        let mut file = self.file.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        file.write_all(text.as_bytes())?;
        file.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(combination: usize, mode: usize) -> Row {
        Row {
            combination,
            values: vec![34.5e6, 0.1 + 0.2],
            mu: 0.30000000000000004,
            slope: -0.0123456789,
            mode,
            eigenvalue: ComplexEigenvalue {
                real: 1.5e-3,
                imag: 2999.123456789,
                frequency_hz: 477.5712345,
                damping_ratio: -1e-6,
                wavelength: 0.04071234,
            },
            location: Some(EnergyShares { high_rail: 0.1, low_rail: 0.2, wheelset: 0.7000000000000001 }),
            unstable: true,
            mode_id: Some(3),
        }
    }

    /// The header names every column and reads back to the varied keys;
    /// rows read back to the same bits, empty optional fields included.
    #[test]
    fn header_and_rows_parse_back() {
        let keys = vec!["sleeper.k_v".to_string(), "friction.mu".to_string()];
        let h = header(&keys);
        assert!(h.starts_with("combination,sleeper.k_v,friction.mu,mu,slope,mode,frequency_hz,damping_ratio"), "{h}");
        assert!(h.ends_with("wheelset_share,unstable,mode_id"), "{h}");
        assert_eq!(keys_of_header(&h).unwrap(), keys);
        let mut r = row(7, 2);
        assert_eq!(Row::parse(&r.line(), 2).unwrap(), r);
        r.location = None;
        r.mode_id = None;
        assert_eq!(Row::parse(&r.line(), 2).unwrap(), r);
        assert!(keys_of_header("frequency_hz,damping_ratio").unwrap_err().contains("not a sweep table header"));
        let e = Row::parse(&r.line().replace("true", "yes"), 2).unwrap_err();
        assert!(e.contains("`yes` in unstable"), "{e}");
    }

    /// A stream of rows is a valid table after every append; sorting puts
    /// it in combination order.
    #[test]
    fn streamed_rows_form_a_table() {
        let dir = std::env::temp_dir().join(format!("railmodes-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("modes.csv");
        let keys = vec!["sleeper.k_v".to_string(), "friction.mu".to_string()];
        let stream = RowStream::create(&path, &keys).unwrap();
        assert_eq!(Table::read(&path).unwrap(), Table { keys: keys.clone(), rows: vec![] });
        stream.append(&[row(5, 0), row(5, 1)]).unwrap();
        stream.append(&[row(2, 0)]).unwrap();
        let mut table = Table::read(&path).unwrap();
        assert_eq!(table.rows.len(), 3);
        table.sort();
        assert_eq!(table.rows.iter().map(|r| (r.combination, r.mode)).collect::<Vec<_>>(), [(2, 0), (5, 0), (5, 1)]);
        table.write(&path).unwrap();
        assert_eq!(Table::read(&path).unwrap(), table);

        // Merging: the shards in any order give the sorted whole; a shard of
        // another sweep or a repeated one is refused by name.
        let (a, b, other) = (dir.join("a.csv"), dir.join("b.csv"), dir.join("other.csv"));
        Table { keys: keys.clone(), rows: vec![row(5, 0), row(5, 1)] }.write(&a).unwrap();
        Table { keys: keys.clone(), rows: vec![row(2, 0)] }.write(&b).unwrap();
        assert_eq!(merge(&[&a, &b]).unwrap(), table);
        Table { keys: vec!["sleeper.k_v".into()], rows: vec![] }.write(&other).unwrap();
        let e = merge(&[&a, &other]).unwrap_err().to_string();
        assert!(e.contains("other.csv") && e.contains("differ from those of") && e.contains("a.csv"), "{e}");
        let e = merge(&[&a, &b, &a]).unwrap_err().to_string();
        assert!(e.contains("parameter set 5 is in both"), "{e}");
        std::fs::write(&other, "frequency_hz,damping_ratio\n1,2\n").unwrap();
        let e = merge(&[&a, &other]).unwrap_err().to_string();
        assert!(e.contains("other.csv line 1: not a sweep table header"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
