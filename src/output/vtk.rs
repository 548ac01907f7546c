//! Binary VTK unstructured grids (`.vtu`, raw appended data) and the `.pvd`
//! time series that ParaView opens. Hand-written (about 60 lines) because the
//! vtkio crate's compressed output does not open in ParaView and its raw
//! writer is ten times slower (shared/CRATES.md).

use super::Row;
use std::io::Write;
use std::path::Path;
use talus_solver::files::atomic_write;
use talus_solver::space::Real;

/// How one array's values of row k are written, little-endian.
type Put = fn(usize, &Row, &mut dyn Write) -> std::io::Result<()>;

fn f64s(w: &mut dyn Write, values: &[Real]) -> std::io::Result<()> {
    values
        .iter()
        .try_for_each(|v| w.write_all(&v.to_le_bytes()))
}

/// The arrays of a frame: name, VTK type, components, bytes per value, and
/// the values of row k.
const ARRAYS: [(&str, &str, usize, usize, Put); 11] = [
    ("points", "Float64", 3, 8, |_, r, w| f64s(w, &r.x)),
    ("connectivity", "Int64", 1, 8, |k, _, w| {
        w.write_all(&(k as i64).to_le_bytes())
    }),
    ("offsets", "Int64", 1, 8, |k, _, w| {
        w.write_all(&(k as i64 + 1).to_le_bytes())
    }),
    ("types", "UInt8", 1, 1, |_, _, w| w.write_all(&[1])),
    ("velocity", "Float64", 3, 8, |_, r, w| f64s(w, &r.v)),
    ("density", "Float64", 1, 8, |_, r, w| f64s(w, &[r.rho])),
    ("pressure", "Float64", 1, 8, |_, r, w| f64s(w, &[r.p])),
    ("stress", "Float64", 6, 8, |_, r, w| f64s(w, &r.s)),
    ("adps", "Float64", 1, 8, |_, r, w| f64s(w, &[r.adps])),
    ("material", "Int32", 1, 4, |_, r, w| {
        w.write_all(&(r.material as i32).to_le_bytes())
    }),
    ("soil", "UInt8", 1, 1, |_, r, w| {
        w.write_all(&[r.soil as u8])
    }),
];

/// Writes particles as VTK vertex cells with their fields as point data.
/// `rows` gives the particles anew for each array, so that a frame is
/// written as it is read, whatever its size (the terrain of a field case
/// is millions of particles).
pub fn write_vtu<I: Iterator<Item = Row>>(
    path: &Path,
    rows: impl Fn() -> I,
) -> std::io::Result<()> {
    let n = rows().count();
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
        for (k, (name, ty, comps, size, _)) in ARRAYS.iter().enumerate() {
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
            offset += 8 + n * comps * size;
            match k {
                0 => writeln!(w, "</Points>")?,
                3 => writeln!(w, "</Cells>")?,
                _ => {}
            }
        }
        writeln!(w, "</PointData></Piece></UnstructuredGrid>")?;
        write!(w, r#"<AppendedData encoding="raw">_"#)?;
        for (_, _, comps, size, put) in &ARRAYS {
            w.write_all(&((n * comps * size) as u64).to_le_bytes())?;
            for (k, row) in rows().enumerate() {
                put(k, &row, w)?;
            }
        }
        writeln!(w, "</AppendedData></VTKFile>")
    })
}

/// The ParaView collection listing every frame with its time, each as
/// part 0, and with each the `boundary` file (written once: the walls and
/// terrain do not move) as part 1, so that ParaView shows both at every
/// time.
pub fn write_pvd(
    path: &Path,
    frames: &[(Real, String)],
    boundary: Option<&str>,
) -> std::io::Result<()> {
    atomic_write(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian"><Collection>"#
        )?;
        for (t, file) in frames {
            writeln!(w, r#"<DataSet timestep="{t}" part="0" file="{file}"/>"#)?;
            if let Some(boundary) = boundary {
                writeln!(w, r#"<DataSet timestep="{t}" part="1" file="{boundary}"/>"#)?;
            }
        }
        writeln!(w, "</Collection></VTKFile>")
    })
}
