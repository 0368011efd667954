//! `--export-matrices DIR`: the unconstrained K, M, C in Matrix Market format
//! and a JSON description of the constraints and contacts, enough to rebuild
//! the tied eigenproblem in another tool (see `scripts/check_modes.py`).
//! With a complex solve, also the projected and the full reduced
//! non-symmetric matrices (`scripts/check_complex.py` solves them with scipy).
//! `inp` writes the model as an ABAQUS/CalculiX input deck; `solution` the
//! JSON and CSV of a complex solve; `vtu` the ParaView files of the modes;
//! `frames` a mode's animation as PNG frames and a GIF.

pub mod frames;
pub mod inp;
pub mod solution;
pub mod vtu;

pub use solution::{solution_csv, solution_json};

use std::io::Write;
use std::path::Path;

use faer::sparse::SparseColMat;
use faer::Mat;
use serde::Serialize;

use crate::output::{create_dir, write_atomic, OutputError};
use crate::solver::analysis::band::Band;
use crate::solver::analysis::stability::{ComplexEigenvalue, SolveParameters};
use crate::solver::analysis::{Analysis, ComplexSolution};
use crate::solver::model::constraints::LinearConstraint;
use crate::solver::model::contact::Side;
use crate::solver::model::statics::StaticContactForces;
use crate::solver::model::Model;

/// Writes a sparse matrix, 1-based indices: a symmetric one as its lower
/// triangle, a general one whole.
pub fn write_matrix_market(path: &Path, a: &SparseColMat<usize, f64>, symmetric: bool) -> Result<(), OutputError> {
    let sym = a.symbolic();
    let (col_ptr, row_idx, val) = (sym.col_ptr(), sym.row_idx(), a.val());
    let kept = |p: usize, j: usize| !symmetric || row_idx[p] >= j;
    let count: usize = (0..a.ncols()).map(|j| (col_ptr[j]..col_ptr[j + 1]).filter(|&p| kept(p, j)).count()).sum();
    write_atomic(path, |w| {
        let kind = if symmetric { "symmetric" } else { "general" };
        writeln!(w, "%%MatrixMarket matrix coordinate real {kind}")?;
        writeln!(w, "% railmodes: SI units, DOF order as described in the JSON beside this file")?;
        writeln!(w, "{} {} {}", a.nrows(), a.ncols(), count)?;
        for j in 0..a.ncols() {
            for p in col_ptr[j]..col_ptr[j + 1] {
                if kept(p, j) {
                    writeln!(w, "{} {} {:e}", row_idx[p] + 1, j + 1, val[p])?;
                }
            }
        }
        Ok(())
    })
}

/// Writes a dense matrix in Matrix Market array format (column-major).
pub fn write_dense_matrix_market(path: &Path, a: &Mat<f64>) -> Result<(), OutputError> {
    write_atomic(path, |w| {
        writeln!(w, "%%MatrixMarket matrix array real general")?;
        writeln!(w, "% railmodes: projected onto the tied normal modes (modal coordinates)")?;
        writeln!(w, "{} {}", a.nrows(), a.ncols())?;
        for j in 0..a.ncols() {
            for i in 0..a.nrows() {
                writeln!(w, "{:e}", a[(i, j)])?;
            }
        }
        Ok(())
    })
}

#[derive(Serialize)]
struct ContactExport<'a> {
    side: Side,
    /// Normal gap g = n·(u_wheel − u_rail point) = Σ w u[dof] (0-based DOFs).
    normal_gap: &'a LinearConstraint,
    /// Relative tangential displacement along the friction direction.
    friction_slip: &'a LinearConstraint,
    normal: [f64; 3],
    friction_direction: [f64; 3],
    normal_force: Option<f64>,
    friction_force: Option<f64>,
    slip_speed: f64,
    wheel_node: usize,
    rail_node: usize,
    point: [f64; 3],
}

#[derive(Serialize)]
struct ModelExport<'a> {
    scenario: &'a str,
    ndof: usize,
    /// 0-based DOFs fixed at zero (rail end translations).
    fixed_dofs: &'a [usize],
    /// Constraints Σ w u[dof] = 0 of the frictionless tied system: the
    /// contacts' normal gaps.
    ties: Vec<LinearConstraint>,
    /// The distributing couplings of the beam rails to their solid segments
    /// (six rows per joint; each row's first DOF is the beam node's, the one
    /// eliminated). Empty without a solid segment.
    couplings: &'a [LinearConstraint],
    contacts: Vec<ContactExport<'a>>,
    /// DOFs that may be eliminated by a tie (wheelset DOFs).
    wheelset_dofs: usize,
    cutoff_hz: f64,
    files: [&'a str; 3],
}

/// Writes K.mtx, M.mtx, C.mtx and model.json into `dir`; the contacts' static
/// forces are those of `statics` (the solve's μ), null without a static state.
pub fn export_matrices(model: &Model, statics: Option<&StaticContactForces>, dir: &Path) -> Result<(), OutputError> {
    create_dir(dir)?;
    write_matrix_market(&dir.join("K.mtx"), &model.matrices.stiffness, true)?;
    write_matrix_market(&dir.join("M.mtx"), &model.matrices.mass, true)?;
    write_matrix_market(&dir.join("C.mtx"), &model.matrices.damping, true)?;
    let gaps = model.contact_ties();
    let slips: Vec<LinearConstraint> =
        model.contacts.iter().map(|c| model.relative_displacement(c, c.frame.friction)).collect();
    let contacts = model
        .contacts
        .iter()
        .enumerate()
        .map(|(i, c)| ContactExport {
            side: c.side,
            normal_gap: &gaps[i],
            friction_slip: &slips[i],
            normal: c.frame.normal.to_array(),
            friction_direction: c.frame.friction.to_array(),
            normal_force: statics.map(|s| s.normal[i]),
            friction_force: statics.map(|s| s.friction[i]),
            slip_speed: c.frame.slip_speed,
            wheel_node: c.wheel_node,
            rail_node: c.rail_node,
            point: c.point.to_array(),
        })
        .collect();
    let export = ModelExport {
        scenario: &model.scenario.name,
        ndof: model.ndof,
        fixed_dofs: &model.fixed_dofs,
        ties: gaps.clone(),
        couplings: &model.couplings,
        contacts,
        wheelset_dofs: 3 * model.wheelset.mesh.nodes.len(),
        cutoff_hz: model.scenario.analysis.cutoff_hz,
        files: ["K.mtx", "M.mtx", "C.mtx"],
    };
    let json = serde_json::to_string_pretty(&export)
        .map_err(|e| OutputError { path: dir.join("model.json").display().to_string(), cause: e.to_string() })?;
    write_atomic(&dir.join("model.json"), |w| w.write_all(json.as_bytes()))
}

#[derive(Serialize)]
struct ComplexExport<'a> {
    parameters: &'a SolveParameters,
    band: Band,
    /// DOFs of the full reduced system (the tied DOFs q, n − m).
    reduced_dofs: usize,
    /// Normal modes of the projection.
    projected_on: usize,
    /// railmodes' eigenvalues in the band, most unstable first.
    eigenvalues: &'a [ComplexEigenvalue],
    files: [&'a str; 6],
}

/// Writes the projected pencil (dense, modal coordinates) and the full
/// reduced system of eq. (25) (sparse, non-symmetric, on the tied DOFs) for
/// the solve's parameters, and complex.json describing them.
pub fn export_reduced_system(analysis: &Analysis, solution: &ComplexSolution, dir: &Path) -> Result<(), OutputError> {
    create_dir(dir)?;
    let failed = |e: &dyn std::fmt::Display| OutputError { path: dir.display().to_string(), cause: e.to_string() };
    let pencil = analysis.stability.pencil(&solution.parameters).map_err(|e| failed(&e))?;
    write_dense_matrix_market(&dir.join("projected_M.mtx"), &pencil.mass)?;
    write_dense_matrix_market(&dir.join("projected_C.mtx"), &pencil.damping)?;
    write_dense_matrix_market(&dir.join("projected_K.mtx"), &pencil.stiffness)?;
    let reduced = analysis.stability.reduced_system(&analysis.tied, &solution.parameters).map_err(|e| failed(&e))?;
    write_matrix_market(&dir.join("reduced_M.mtx"), &reduced.mass, false)?;
    write_matrix_market(&dir.join("reduced_C.mtx"), &reduced.damping, false)?;
    write_matrix_market(&dir.join("reduced_K.mtx"), &reduced.stiffness, false)?;
    let export = ComplexExport {
        parameters: &solution.parameters,
        band: solution.band,
        reduced_dofs: reduced.mass.nrows(),
        projected_on: solution.projected_on,
        eigenvalues: &solution.eigenvalues,
        files: [
            "projected_M.mtx",
            "projected_C.mtx",
            "projected_K.mtx",
            "reduced_M.mtx",
            "reduced_C.mtx",
            "reduced_K.mtx",
        ],
    };
    let json = serde_json::to_string_pretty(&export).map_err(|e| failed(&e))?;
    write_atomic(&dir.join("complex.json"), |w| w.write_all(json.as_bytes()))
}
