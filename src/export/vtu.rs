//! ParaView files of a complex solve (`railmodes export-vtu`): the model as
//! a VTK unstructured grid, one `.vtu` per complex mode with its shape as
//! point fields, and a `.pvd` collection that ParaView opens as a series of
//! modes. The layout is described in docs/formats.md.
//!
//! The grid: the wheelset's solids as quadratic hexahedra and wedges, each
//! rail as a chain of lines between its beam nodes, and every spring–damper
//! to ground as a short line from the point it acts on to a fixed end.
//! Grid point k is model node k for every node, so a point field reads
//! against the model's node numbering; the springs' points come after.
//!
//! vtkio writes the grid (points, cells, point and cell data, base64
//! binary), but it has no XML `FieldData`: each mode's eigenvalue is added
//! as a `<FieldData>` block right after the `<UnstructuredGrid>` tag. vtkio
//! has no `.pvd` collection either; that small XML file is written here.

use std::io::Write;
use std::path::{Path, PathBuf};

use faer::c64;
use glam::DVec3;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

use crate::output::{create_dir, write_atomic, OutputError};
use crate::solver::analysis::stability::{ComplexMode, SolveParameters};
use crate::solver::model::{Model, Part, SupportKind};

/// Length of the line that draws a spring to ground, m: from the point the
/// spring acts on to its fixed end, against the spring's axis (a vertical
/// spring hangs below its point).
pub const SPRING_LINE_LENGTH: f64 = 0.05;

/// The mesh alone, without mode fields.
pub const MESH_FILE: &str = "mesh.vtu";
/// The collection of the mode files.
pub const COLLECTION_FILE: &str = "modes.pvd";

/// VTK node k of a quadratic wedge is C3D15 node `WEDGE15_TO_VTK[k]`. Both
/// number corners, then the mid-edge nodes of the first triangle, the second
/// triangle and the edges between them, in the same pattern; but VTK's first
/// triangle (0, 1, 2) faces away from the second by the right-hand rule
/// (vtkQuadraticWedge's face table), C3D15's faces towards it. Swapping the
/// two triangles turns one into the other.
const WEDGE15_TO_VTK: [usize; 15] = [3, 4, 5, 0, 1, 2, 9, 10, 11, 6, 7, 8, 12, 13, 14];
// C3D20 and VTK_QUADRATIC_HEXAHEDRON number their 20 nodes alike (corners,
// bottom, top and vertical mid-edges), with the same orientation.

/// What a grid cell draws (cell field `kind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellKind {
    Solid = 0,
    RailBeam = 1,
    SuspensionSpring = 2,
    SleeperSpring = 3,
}

/// How a grid point moves with the model's DOFs.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Carrier {
    /// A model node: its three translations.
    Node(usize),
    /// A point on a rigid offset r from a beam node: u + θ × r.
    Offset { node: usize, offset: DVec3 },
    /// The fixed end of a spring.
    Ground,
}

/// The model as a VTK unstructured grid, built once and written with each
/// mode's fields.
pub struct VtuGrid {
    points: Vec<DVec3>,
    carriers: Vec<Carrier>,
    connectivity: Vec<u64>,
    /// End of each cell in `connectivity`.
    offsets: Vec<u64>,
    types: Vec<CellType>,
    /// `Part::index` of the body each cell belongs to.
    parts: Vec<i32>,
    kinds: Vec<i32>,
}

impl VtuGrid {
    pub fn new(model: &Model) -> VtuGrid {
        let mut grid = VtuGrid {
            points: model.positions.clone(),
            carriers: (0..model.positions.len()).map(Carrier::Node).collect(),
            connectivity: Vec::new(),
            offsets: Vec::new(),
            types: Vec::new(),
            parts: Vec::new(),
            kinds: Vec::new(),
        };
        let mesh = &model.wheelset.mesh;
        for element in &mesh.hex20 {
            grid.add_cell(element, CellType::QuadraticHexahedron, Part::Wheelset, CellKind::Solid);
        }
        for element in &mesh.wedge15 {
            let nodes = WEDGE15_TO_VTK.map(|k| element[k]);
            grid.add_cell(&nodes, CellType::QuadraticWedge, Part::Wheelset, CellKind::Solid);
        }
        for rail in &model.rails {
            for (a, b) in rail.beam_elements() {
                grid.add_cell(&[a, b], CellType::Line, model.part[a], CellKind::RailBeam);
            }
            if let Some(segment) = &rail.solid {
                for element in &segment.solid.mesh.wedge15 {
                    let nodes = WEDGE15_TO_VTK.map(|k| segment.first_node + element[k]);
                    grid.add_cell(&nodes, CellType::QuadraticWedge, model.part[nodes[0]], CellKind::Solid);
                }
            }
        }
        for support in &model.supports {
            // A solid node carries its spring itself; a beam node through a
            // rigid offset to the rail foot.
            let attached = if model.node_dofs(support.node) == 3 {
                support.node
            } else {
                grid.add_point(
                    model.positions[support.node] + support.offset,
                    Carrier::Offset { node: support.node, offset: support.offset },
                )
            };
            let ground =
                grid.add_point(grid.points[attached] - SPRING_LINE_LENGTH * DVec3::AXES[support.axis], Carrier::Ground);
            let kind = match support.kind {
                SupportKind::Suspension => CellKind::SuspensionSpring,
                SupportKind::Sleeper(_) => CellKind::SleeperSpring,
            };
            grid.add_cell(&[attached, ground], CellType::Line, model.part[support.node], kind);
        }
        grid
    }

    fn add_point(&mut self, position: DVec3, carrier: Carrier) -> usize {
        self.points.push(position);
        self.carriers.push(carrier);
        self.points.len() - 1
    }

    fn add_cell(&mut self, nodes: &[usize], kind: CellType, part: Part, cell_kind: CellKind) {
        self.connectivity.extend(nodes.iter().map(|&n| n as u64));
        self.offsets.push(self.connectivity.len() as u64);
        self.types.push(kind);
        self.parts.push(part.index() as i32);
        self.kinds.push(cell_kind as i32);
    }

    pub fn point_count(&self) -> usize {
        self.points.len()
    }

    pub fn cell_count(&self) -> usize {
        self.types.len()
    }

    /// The complex translation of every grid point for a shape on the
    /// model's DOFs (3 translations first at each node's first DOF).
    fn translations(&self, model: &Model, shape: &[c64]) -> Vec<[c64; 3]> {
        let at = |node: usize| -> [c64; 3] {
            let d = model.first_dof[node];
            [shape[d], shape[d + 1], shape[d + 2]]
        };
        self.carriers
            .iter()
            .map(|carrier| match *carrier {
                Carrier::Node(node) => at(node),
                Carrier::Offset { node, offset: r } => {
                    let [ux, uy, uz] = at(node);
                    let d = model.first_dof[node] + 3;
                    let [tx, ty, tz] = [shape[d], shape[d + 1], shape[d + 2]];
                    [ux + ty * r.z - tz * r.y, uy + tz * r.x - tx * r.z, uz + tx * r.y - ty * r.x]
                }
                Carrier::Ground => [c64::new(0.0, 0.0); 3],
            })
            .collect()
    }

    /// The point fields of a mode: Re φ, Im φ, |φ| and the phase of each
    /// component.
    fn mode_fields(&self, model: &Model, shape: &[c64]) -> Vec<Attribute> {
        let u = self.translations(model, shape);
        let flat = |f: fn(&c64) -> f64| -> Vec<f64> { u.iter().flatten().map(f).collect() };
        vec![
            Attribute::vectors("phi_re").with_data(flat(|z| z.re)),
            Attribute::vectors("phi_im").with_data(flat(|z| z.im)),
            Attribute::scalars("phi_abs", 1)
                .with_data(u.iter().map(|p| p.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()).collect::<Vec<f64>>()),
            Attribute::generic("phi_phase_deg", 3).with_data(flat(|z| z.im.atan2(z.re).to_degrees())),
        ]
    }

    /// The grid as vtkio's model, with the given point fields.
    fn vtk(&self, point_fields: Vec<Attribute>) -> Vtk {
        let piece = UnstructuredGridPiece {
            points: self.points.iter().flat_map(|p| p.to_array()).collect::<Vec<f64>>().into(),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity: self.connectivity.clone(),
                    offsets: self.offsets.clone(),
                },
                types: self.types.clone(),
            },
            data: Attributes {
                point: point_fields,
                cell: vec![
                    Attribute::scalars("part", 1).with_data(self.parts.clone()),
                    Attribute::generic("kind", 1).with_data(self.kinds.clone()),
                ],
            },
        };
        Vtk {
            version: Version::new((1, 0)),
            title: String::new(),
            byte_order: ByteOrder::LittleEndian,
            data: DataSet::inline(piece),
            file_path: None,
        }
    }

    /// Writes the grid with `point_fields` and the scalar `field_data` to
    /// `path` (atomically).
    fn write(&self, path: &Path, point_fields: Vec<Attribute>, field_data: &[(&str, f64)]) -> Result<(), OutputError> {
        let failed =
            |cause: &dyn std::fmt::Display| OutputError { path: path.display().to_string(), cause: cause.to_string() };
        let mut xml = Vec::new();
        self.vtk(point_fields).write_xml(&mut xml).map_err(|e| failed(&e))?;
        let xml = with_field_data(xml, field_data).map_err(|e| failed(&e))?;
        write_atomic(path, |w| w.write_all(&xml))
    }
}

/// Inserts a `<FieldData>` block of one-value Float64 arrays after the
/// `<UnstructuredGrid>` tag of vtkio's output, where VTK's XML readers take
/// a data set's field data.
fn with_field_data(xml: Vec<u8>, values: &[(&str, f64)]) -> Result<Vec<u8>, String> {
    if values.is_empty() {
        return Ok(xml);
    }
    const TAG: &[u8] = b"<UnstructuredGrid>";
    let at = xml
        .windows(TAG.len())
        .position(|w| w == TAG)
        .ok_or("vtkio wrote no <UnstructuredGrid> tag to put the field data after")?
        + TAG.len();
    let mut block = String::from("<FieldData>");
    for (name, value) in values {
        block.push_str(&format!(
            "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfTuples=\"1\" format=\"ascii\">{value:e}</DataArray>"
        ));
    }
    block.push_str("</FieldData>");
    let mut out = Vec::with_capacity(xml.len() + block.len());
    out.extend_from_slice(&xml[..at]);
    out.extend_from_slice(block.as_bytes());
    out.extend_from_slice(&xml[at..]);
    Ok(out)
}

/// What [`export_vtu`] wrote.
#[derive(Debug)]
pub struct VtuExport {
    pub points: usize,
    pub cells: usize,
    /// The mode files in series order (rising frequency).
    pub modes: Vec<PathBuf>,
    pub collection: PathBuf,
}

/// File name of the k-th mode (1-based) of the series.
pub fn mode_file_name(k: usize) -> String {
    format!("mode_{k:03}.vtu")
}

/// Writes `mesh.vtu`, one `mode_NNN.vtu` per mode by rising frequency and
/// `modes.pvd` (their collection, timestep = NNN) into `dir`, creating it.
pub fn export_vtu(
    model: &Model,
    modes: &[ComplexMode],
    parameters: &SolveParameters,
    dir: &Path,
) -> Result<VtuExport, OutputError> {
    create_dir(dir)?;
    let grid = VtuGrid::new(model);
    grid.write(&dir.join(MESH_FILE), Vec::new(), &[])?;
    let mut by_frequency: Vec<&ComplexMode> = modes.iter().collect();
    // Friction couples modes into pairs of one frequency, one growing and
    // one decaying: the growing one first.
    by_frequency.sort_by(|a, b| {
        let (a, b) = (&a.eigenvalue, &b.eigenvalue);
        a.frequency_hz.total_cmp(&b.frequency_hz).then(a.damping_ratio.total_cmp(&b.damping_ratio))
    });
    let mut files = Vec::with_capacity(by_frequency.len());
    for (i, mode) in by_frequency.iter().enumerate() {
        let e = &mode.eigenvalue;
        let path = dir.join(mode_file_name(i + 1));
        let field_data = [
            ("mode", (i + 1) as f64),
            ("frequency_hz", e.frequency_hz),
            ("damping_ratio", e.damping_ratio),
            ("real", e.real),
            ("imag", e.imag),
            ("wavelength_m", e.wavelength),
            ("mu", parameters.mu),
        ];
        grid.write(&path, grid.mode_fields(model, &mode.shape), &field_data)?;
        files.push(path);
    }
    let collection = dir.join(COLLECTION_FILE);
    write_atomic(&collection, |w| {
        writeln!(w, "<?xml version=\"1.0\"?>")?;
        writeln!(w, "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">")?;
        writeln!(w, "  <Collection>")?;
        for k in 1..=files.len() {
            writeln!(w, "    <DataSet timestep=\"{k}\" group=\"\" part=\"0\" file=\"{}\"/>", mode_file_name(k))?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })?;
    Ok(VtuExport { points: grid.point_count(), cells: grid.cell_count(), modes: files, collection })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The permutation maps each VTK edge (corner pair, vtkQuadraticWedge's
    /// edge table) onto a C3D15 edge whose mid-edge node it takes along.
    #[test]
    fn wedge_permutation_keeps_every_edge_with_its_mid_node() {
        // (corner, corner, mid-edge node): VTK's table, and C3D15's
        // (ABAQUS manual, C3D15 node numbering; the same as solver::model::elements::solid's).
        let vtk =
            [(0, 1, 6), (1, 2, 7), (2, 0, 8), (3, 4, 9), (4, 5, 10), (5, 3, 11), (0, 3, 12), (1, 4, 13), (2, 5, 14)];
        let c3d15 = vtk;
        for (a, b, mid) in vtk {
            let (a, b, mid) = (WEDGE15_TO_VTK[a], WEDGE15_TO_VTK[b], WEDGE15_TO_VTK[mid]);
            let found = c3d15.iter().any(|&(p, q, m)| m == mid && ((p, q) == (a, b) || (q, p) == (a, b)));
            assert!(found, "VTK edge maps to C3D15 corners {a}, {b} with mid node {mid}, not an edge of C3D15");
        }
        let mut sorted = WEDGE15_TO_VTK;
        sorted.sort();
        assert_eq!(sorted, std::array::from_fn(|i| i), "not a permutation");
    }

    #[test]
    fn field_data_goes_after_the_grid_tag() {
        let xml = b"<VTKFile><UnstructuredGrid><Piece/></UnstructuredGrid></VTKFile>".to_vec();
        let out = String::from_utf8(with_field_data(xml, &[("frequency_hz", 12.5)]).unwrap()).unwrap();
        assert_eq!(
            out,
            "<VTKFile><UnstructuredGrid><FieldData><DataArray type=\"Float64\" Name=\"frequency_hz\" \
             NumberOfTuples=\"1\" format=\"ascii\">1.25e1</DataArray></FieldData><Piece/></UnstructuredGrid></VTKFile>"
        );
        assert!(with_field_data(b"<VTKFile/>".to_vec(), &[("mu", 0.4)]).is_err());
    }
}
