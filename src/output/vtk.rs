//! Binary VTK unstructured grids (`.vtu`, raw appended data) and the `.pvd`
//! time series that ParaView opens. Hand-written (about 60 lines) because the
//! vtkio crate's compressed output does not open in ParaView and its raw
//! writer is ten times slower (shared/CRATES.md).

use super::Row;
use crate::files::atomic_write;
use crate::space::Real;
use std::path::Path;

/// Writes particles as VTK vertex cells with their fields as point data.
pub fn write_vtu(path: &Path, rows: impl Iterator<Item = Row>) -> std::io::Result<()> {
    let rows: Vec<Row> = rows.collect();
    let n = rows.len();
    let f64s = |f: &dyn Fn(&Row) -> Vec<Real>| -> Vec<u8> {
        rows.iter()
            .flat_map(f)
            .flat_map(|v| v.to_le_bytes())
            .collect()
    };
    // (name, VTK type, components, little-endian bytes)
    let arrays: Vec<(&str, &str, usize, Vec<u8>)> = vec![
        ("points", "Float64", 3, f64s(&|r| r.x.to_vec())),
        (
            "connectivity",
            "Int64",
            1,
            (0..n as i64).flat_map(|i| i.to_le_bytes()).collect(),
        ),
        (
            "offsets",
            "Int64",
            1,
            (1..=n as i64).flat_map(|i| i.to_le_bytes()).collect(),
        ),
        ("types", "UInt8", 1, vec![1u8; n]),
        ("velocity", "Float64", 3, f64s(&|r| r.v.to_vec())),
        ("density", "Float64", 1, f64s(&|r| vec![r.rho])),
        ("pressure", "Float64", 1, f64s(&|r| vec![r.p])),
        ("stress", "Float64", 6, f64s(&|r| r.s.to_vec())),
        ("adps", "Float64", 1, f64s(&|r| vec![r.adps])),
        (
            "material",
            "Int32",
            1,
            rows.iter()
                .flat_map(|r| (r.material as i32).to_le_bytes())
                .collect(),
        ),
        (
            "soil",
            "UInt8",
            1,
            rows.iter().map(|r| r.soil as u8).collect(),
        ),
    ];
    atomic_write(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
        )?;
        writeln!(
            w,
            r#"<UnstructuredGrid><Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#
        )?;
        let mut offset = 0usize;
        for (k, (name, ty, comps, bytes)) in arrays.iter().enumerate() {
            match k {
                0 => writeln!(w, "<Points>")?,
                1 => writeln!(w, "<Cells>")?,
                4 => writeln!(w, "<PointData>")?,
                _ => {}
            }
            writeln!(
                w,
                r#"<DataArray type="{ty}" Name="{name}" NumberOfComponents="{comps}" format="appended" offset="{offset}"/>"#
            )?;
            offset += 8 + bytes.len();
            match k {
                0 => writeln!(w, "</Points>")?,
                3 => writeln!(w, "</Cells>")?,
                _ => {}
            }
        }
        writeln!(w, "</PointData></Piece></UnstructuredGrid>")?;
        write!(w, r#"<AppendedData encoding="raw">_"#)?;
        for (_, _, _, bytes) in &arrays {
            w.write_all(&(bytes.len() as u64).to_le_bytes())?;
            w.write_all(bytes)?;
        }
        writeln!(w, "</AppendedData></VTKFile>")
    })
}

/// The ParaView collection listing every frame with its time.
pub fn write_pvd(path: &Path, frames: &[(Real, String)]) -> std::io::Result<()> {
    atomic_write(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian"><Collection>"#
        )?;
        for (t, file) in frames {
            writeln!(w, r#"<DataSet timestep="{t}" part="0" file="{file}"/>"#)?;
        }
        writeln!(w, "</Collection></VTKFile>")
    })
}
