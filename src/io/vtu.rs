//! VTK XML unstructured-grid output (`.vtu`, ASCII data arrays, VTK_HEXAHEDRON = 12), readable
//! by ParaView and meshio (meshio rejects raw appended binary, so ASCII is used).

use super::atomic::write_atomic;
use crate::error::{Error, Result};
use crate::mesh::HexMesh;
use std::fmt::Write as _;
use std::path::Path;

/// A field attached to points (one value per vertex) or cells (one per cell).
#[derive(Debug, Clone, Copy)]
pub enum FieldData<'a> {
    /// One scalar per entity.
    Scalar(&'a [f64]),
    /// One 3-vector per entity.
    Vector(&'a [[f64; 3]]),
}

impl FieldData<'_> {
    fn len(&self) -> usize {
        match self {
            FieldData::Scalar(s) => s.len(),
            FieldData::Vector(v) => v.len(),
        }
    }
}

fn check_fields(path: &Path, kind: &str, n: usize, fields: &[(&str, FieldData)]) -> Result<()> {
    for (name, f) in fields {
        if f.len() != n {
            return Err(Error::invalid(
                format!("{kind} field '{name}' for {}", path.display()),
                format!("{} values", f.len()),
                format!("{n} values (one per {kind})"),
            ));
        }
        let finite = match f {
            FieldData::Scalar(s) => s.iter().all(|x| x.is_finite()),
            FieldData::Vector(v) => v.iter().all(|x| x.iter().all(|y| y.is_finite())),
        };
        if !finite {
            return Err(Error::invalid(
                format!("{kind} field '{name}' for {}", path.display()),
                "a NaN or infinite value",
                "finite values only",
            ));
        }
        if name.is_empty() || name.contains(['"', '<', '>', '&']) {
            return Err(Error::invalid(
                "field name",
                name,
                "a non-empty name without quotes, <, > or &",
            ));
        }
    }
    Ok(())
}

fn push_field(out: &mut String, name: &str, f: &FieldData) {
    match f {
        FieldData::Scalar(s) => {
            let _ = writeln!(
                out,
                "        <DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
            );
            for x in s.iter() {
                let _ = writeln!(out, "{x:e}");
            }
        }
        FieldData::Vector(v) => {
            let _ = writeln!(
                out,
                "        <DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">"
            );
            for x in v.iter() {
                let _ = writeln!(out, "{:e} {:e} {:e}", x[0], x[1], x[2]);
            }
        }
    }
    out.push_str("        </DataArray>\n");
}

/// Write `mesh` with its point and cell fields to `path` (ASCII VTU, atomically). Values are
/// printed in shortest round-trip form, so reading them back gives the same `f64`s.
/// Errors: a field of the wrong length, a non-finite value, or an I/O failure (named).
pub fn write_vtu(
    path: &Path,
    mesh: &HexMesh,
    point_data: &[(&str, FieldData)],
    cell_data: &[(&str, FieldData)],
) -> Result<()> {
    check_fields(path, "point", mesh.vertices.len(), point_data)?;
    check_fields(path, "cell", mesh.cells.len(), cell_data)?;
    let mut s = String::with_capacity(64 * (mesh.vertices.len() + mesh.cells.len()) + 1024);
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
    );
    s.push_str("  <UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        mesh.vertices.len(),
        mesh.cells.len()
    );
    s.push_str("      <Points>\n");
    s.push_str(
        "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n",
    );
    for v in &mesh.vertices {
        let _ = writeln!(s, "{:e} {:e} {:e}", v[0], v[1], v[2]);
    }
    s.push_str("        </DataArray>\n      </Points>\n      <Cells>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    for c in &mesh.cells {
        let _ = writeln!(
            s,
            "{} {} {} {} {} {} {} {}",
            c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
        );
    }
    s.push_str("        </DataArray>\n");
    s.push_str("        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for i in 0..mesh.cells.len() {
        let _ = writeln!(s, "{}", 8 * (i + 1));
    }
    s.push_str("        </DataArray>\n");
    s.push_str("        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for _ in 0..mesh.cells.len() {
        s.push_str("12\n");
    }
    s.push_str("        </DataArray>\n      </Cells>\n");
    if !point_data.is_empty() {
        s.push_str("      <PointData>\n");
        for (name, f) in point_data {
            push_field(&mut s, name, f);
        }
        s.push_str("      </PointData>\n");
    }
    if !cell_data.is_empty() {
        s.push_str("      <CellData>\n");
        for (name, f) in cell_data {
            push_field(&mut s, name, f);
        }
        s.push_str("      </CellData>\n");
    }
    s.push_str("    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n");
    write_atomic(path, s.as_bytes())
}
