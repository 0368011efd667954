//! A complex solve as files: `--json` (everything a viewer or another tool
//! needs: the scenario, the eigenvalues, the mode shapes on the model's DOFs
//! and the model's geometry) and `--csv` (the table of modes in the band).
//! The fields are described in docs/formats.md.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::output::{write_atomic, OutputError};
use crate::solver::analysis::band::Band;
use crate::solver::analysis::stability::{ComplexEigenvalue, ComplexMode, EigenMethod, OutsideBand, SolveParameters};
use crate::solver::analysis::{Analysis, ComplexSolution};
use crate::solver::model::statics::StaticContactForces;
use crate::solver::model::{ContactPair, Model, Part};
use crate::solver::scenario::Scenario;

/// Identifies the JSON layout; bumped when a field changes meaning.
pub const SOLUTION_FORMAT: &str = "railmodes-solution/1";

/// The CSV header, one row per eigenvalue in the band.
pub const CSV_HEADER: &str = "frequency_hz,damping_ratio,real,imag,wavelength_m,unstable,high_rail_share,low_rail_share,wheelset_share,normal_force_left_abs,normal_force_right_abs";

#[derive(Serialize)]
struct SolutionFile<'a> {
    format: &'static str,
    scenario: &'a Scenario,
    parameters: &'a SolveParameters,
    band: Band,
    zeta_threshold: f64,
    statics: &'a StaticContactForces,
    outside: &'a OutsideBand,
    projected_on: usize,
    method: EigenMethod,
    inverse_iterations: usize,
    eigenvalues: Vec<EigenvalueRow<'a>>,
    modes: Vec<ModeFile<'a>>,
    geometry: Geometry<'a>,
}

#[derive(Serialize)]
struct EigenvalueRow<'a> {
    #[serde(flatten)]
    eigenvalue: &'a ComplexEigenvalue,
    unstable: bool,
}

#[derive(Serialize)]
struct ModeFile<'a> {
    #[serde(flatten)]
    eigenvalue: &'a ComplexEigenvalue,
    unstable: bool,
    /// Kinetic energy shares.
    high_rail: f64,
    low_rail: f64,
    wheelset: f64,
    /// ΔN at [left, right] as [re, im], N per metre of largest displacement.
    normal_force: [[f64; 2]; 2],
    /// The shape on every DOF of the model (full numbering).
    shape_re: Vec<f64>,
    shape_im: Vec<f64>,
}

#[derive(Serialize)]
struct Geometry<'a> {
    ndof: usize,
    /// Undeformed node positions, m.
    positions: Vec<[f64; 3]>,
    /// First DOF of each node: solid nodes own 3 (ux, uy, uz), beam nodes 6
    /// (ux, uy, uz, rx, ry, rz); the rails' warping DOFs follow all of them.
    first_dof: &'a [usize],
    part: &'a [Part],
    /// Wheelset solids (node indices, ABAQUS C3D20 / C3D15 order as in
    /// `solver::model::elements::solid`).
    hex20: &'a [[usize; 20]],
    wedge15: &'a [[usize; 15]],
    rails: Vec<RailGeometry<'a>>,
    contacts: &'a [ContactPair; 2],
}

#[derive(Serialize)]
struct RailGeometry<'a> {
    side: crate::solver::model::contact::Side,
    nodes: &'a [usize],
    /// The warping DOF (rate of twist) of each beam node, parallel to
    /// `nodes`; empty for Timoshenko rails.
    warping_dofs: &'a [usize],
    /// The canted profile frame: profile y′ and z′ in global axes.
    lateral: [f64; 3],
    vertical: [f64; 3],
}

fn geometry(model: &Model) -> Geometry<'_> {
    Geometry {
        ndof: model.ndof,
        positions: model.positions.iter().map(|p| p.to_array()).collect(),
        first_dof: &model.first_dof,
        part: &model.part,
        hex20: &model.wheelset.mesh.hex20,
        wedge15: &model.wheelset.mesh.wedge15,
        rails: model
            .rails
            .iter()
            .map(|r| RailGeometry {
                side: r.side,
                nodes: &r.nodes,
                warping_dofs: &r.warping_dofs,
                lateral: r.frame.lateral.to_array(),
                vertical: r.frame.vertical.to_array(),
            })
            .collect(),
        contacts: &model.contacts,
    }
}

fn mode_file(mode: &ComplexMode, zeta: f64) -> ModeFile<'_> {
    ModeFile {
        eigenvalue: &mode.eigenvalue,
        unstable: mode.eigenvalue.damping_ratio < zeta,
        high_rail: mode.location.high_rail,
        low_rail: mode.location.low_rail,
        wheelset: mode.location.wheelset,
        normal_force: mode.normal_force.map(|z| [z.re, z.im]),
        shape_re: mode.shape.iter().map(|z| z.re).collect(),
        shape_im: mode.shape.iter().map(|z| z.im).collect(),
    }
}

/// Writes the solution as JSON (atomically).
pub fn solution_json(
    path: &Path,
    analysis: &Analysis,
    solution: &ComplexSolution,
    zeta: f64,
) -> Result<(), OutputError> {
    let model = &analysis.model;
    let file = SolutionFile {
        format: SOLUTION_FORMAT,
        scenario: &model.scenario,
        parameters: &solution.parameters,
        band: solution.band,
        zeta_threshold: zeta,
        statics: &solution.statics,
        outside: &solution.outside,
        projected_on: solution.projected_on,
        method: solution.method,
        inverse_iterations: solution.inverse_iterations,
        eigenvalues: solution
            .eigenvalues
            .iter()
            .map(|e| EigenvalueRow { eigenvalue: e, unstable: e.damping_ratio < zeta })
            .collect(),
        modes: solution.modes.iter().map(|m| mode_file(m, zeta)).collect(),
        geometry: geometry(model),
    };
    write_atomic(path, |w| serde_json::to_writer(&mut *w, &file).map_err(std::io::Error::other))
}

/// Writes the table of eigenvalues as CSV (atomically); the shape columns
/// are empty for modes without a computed shape.
pub fn solution_csv(path: &Path, solution: &ComplexSolution, zeta: f64) -> Result<(), OutputError> {
    write_atomic(path, |w| {
        writeln!(w, "{CSV_HEADER}")?;
        for e in &solution.eigenvalues {
            let mode = solution.modes.iter().find(|m| m.eigenvalue == *e);
            let shape = match mode {
                Some(m) => format!(
                    "{},{},{},{},{}",
                    m.location.high_rail,
                    m.location.low_rail,
                    m.location.wheelset,
                    m.normal_force[0].norm(),
                    m.normal_force[1].norm()
                ),
                None => ",,,,".to_string(),
            };
            writeln!(
                w,
                "{},{},{},{},{},{},{shape}",
                e.frequency_hz,
                e.damping_ratio,
                e.real,
                e.imag,
                e.wavelength,
                e.damping_ratio < zeta
            )?;
        }
        Ok(())
    })
}

/// What another command reads back from a `solve --json` file: the scenario
/// as solved, μ, and the modes with their shapes.
#[derive(Debug, Deserialize)]
pub struct StoredSolution {
    pub format: String,
    pub scenario: Scenario,
    pub parameters: StoredParameters,
    pub modes: Vec<StoredMode>,
}

#[derive(Debug, Deserialize)]
pub struct StoredParameters {
    pub mu: f64,
}

/// One mode of the file: its eigenvalue and its shape on the model's DOFs.
#[derive(Debug, Deserialize)]
pub struct StoredMode {
    #[serde(flatten)]
    pub eigenvalue: ComplexEigenvalue,
    pub shape_re: Vec<f64>,
    pub shape_im: Vec<f64>,
}

/// Why a solution file could not be read back; one line each.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("cannot read {path}: {cause}")]
    Unreadable { path: String, cause: String },
    #[error("{path} is not a `railmodes solve --json` file: {cause}")]
    NotSolution { path: String, cause: String },
    #[error("{path}: format `{found}`, this railmodes reads `{SOLUTION_FORMAT}`")]
    Format { path: String, found: String },
    #[error("{path}: mode {mode} has {re} real and {im} imaginary shape values")]
    ShapeLengths { path: String, mode: usize, re: usize, im: usize },
}

/// Reads a `solve --json` file back, checking its format and that every
/// mode's shape has as many real as imaginary values.
pub fn read_solution(path: &Path) -> Result<StoredSolution, ReadError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| ReadError::Unreadable { path: name.clone(), cause: e.to_string() })?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| ReadError::NotSolution { path: name.clone(), cause: e.to_string() })?;
    let found = value.get("format").and_then(|f| f.as_str()).unwrap_or("none").to_string();
    if found != SOLUTION_FORMAT {
        return Err(ReadError::Format { path: name, found });
    }
    let stored: StoredSolution = serde_path_to_error::deserialize(value).map_err(|e| ReadError::NotSolution {
        path: name.clone(),
        cause: format!("field `{}`: {}", e.path(), e.inner().to_string().replace('\n', " ")),
    })?;
    if let Some((mode, m)) = stored.modes.iter().enumerate().find(|(_, m)| m.shape_re.len() != m.shape_im.len()) {
        return Err(ReadError::ShapeLengths { path: name, mode: mode + 1, re: m.shape_re.len(), im: m.shape_im.len() });
    }
    Ok(stored)
}
