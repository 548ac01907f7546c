//! Rasters on a regular north-up grid (DEMs, release thickness, hazard maps),
//! read from and written to ESRI ASCII grids (`.asc`, here) and GeoTIFF
//! (`.tif`, `.tiff`, `geotiff`), chosen by the file's extension.
//!
//! An ESRI ASCII grid is a header of `key value` lines (`ncols`, `nrows`,
//! `xllcorner` or `xllcenter`, `yllcorner` or `yllcenter`, `cellsize`,
//! optionally `NODATA_value`; keys in any case) followed by `nrows x ncols`
//! numbers, the northernmost row first. Written by hand (the format is a
//! dozen lines of parsing; no crate needed, see CRATES.md) so that every
//! problem is reported with the file and what was expected.

pub mod geotiff;

use geotiff::GeoKeys;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use talus_solver::files::atomic_write;
use talus_solver::space::Real;

/// A raster: `nrows x ncols` cells of size `cell`, the lower-left corner of
/// the lower-left cell at `(x0, y0)`; values row by row from the top (north)
/// row, `NaN` where there is no data.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    pub ncols: usize,
    pub nrows: usize,
    pub x0: Real,
    pub y0: Real,
    pub cell: Real,
    pub values: Vec<Real>,
    /// The value that marks no data in the file (written back the same way).
    pub nodata: Real,
    /// A GeoTIFF's coordinate reference system, written back with the raster.
    pub geokeys: Option<GeoKeys>,
}

/// What went wrong reading a raster, with the file it came from.
#[derive(Debug, thiserror::Error)]
#[error("{}: {problem}", path.display())]
pub struct RasterError {
    pub path: PathBuf,
    pub problem: String,
}

impl Raster {
    /// The value of cell (row from the top, column from the left), NaN for no data.
    pub fn get(&self, row: usize, col: usize) -> Real {
        self.values[row * self.ncols + col]
    }

    /// The index of the cell containing plan point (x, y) (y ignored on a
    /// one-row grid), None outside the grid.
    pub fn cell_of(&self, x: Real, y: Real) -> Option<usize> {
        let col = ((x - self.x0) / self.cell).floor();
        let from_bottom = if self.nrows == 1 {
            0.0
        } else {
            ((y - self.y0) / self.cell).floor()
        };
        let inside = col >= 0.0
            && from_bottom >= 0.0
            && (col as usize) < self.ncols
            && (from_bottom as usize) < self.nrows;
        inside.then(|| (self.nrows - 1 - from_bottom as usize) * self.ncols + col as usize)
    }

    /// Centre of cell (row, col) in map coordinates.
    pub fn centre(&self, row: usize, col: usize) -> (Real, Real) {
        (
            self.x0 + (col as Real + 0.5) * self.cell,
            self.y0 + ((self.nrows - 1 - row) as Real + 0.5) * self.cell,
        )
    }

    /// The value at map point `(x, y)`, bilinear between the four nearest
    /// cell centres (a cell's value belongs to its centre, as GIS tools
    /// sample); the nearest centre's along an edge half a cell wide; None
    /// outside the grid or where a cell it needs has no data.
    pub fn sample(&self, x: Real, y: Real) -> Option<Real> {
        // Position in cell-centre units: column c, row counted from the bottom.
        let c = (x - self.x0) / self.cell - 0.5;
        let b = (y - self.y0) / self.cell - 0.5;
        let (last_c, last_b) = ((self.ncols - 1) as Real, (self.nrows - 1) as Real);
        if !(c >= -0.5 && c <= last_c + 0.5 && b >= -0.5 && b <= last_b + 0.5) {
            return None;
        }
        let (c, b) = (c.clamp(0.0, last_c), b.clamp(0.0, last_b));
        let (c0, b0) = (c.floor() as usize, b.floor() as usize);
        let (c1, b1) = ((c0 + 1).min(self.ncols - 1), (b0 + 1).min(self.nrows - 1));
        let (fc, fb) = (c - c0 as Real, b - b0 as Real);
        let at = |col: usize, from_bottom: usize| self.get(self.nrows - 1 - from_bottom, col);
        let v = (1.0 - fb) * ((1.0 - fc) * at(c0, b0) + fc * at(c1, b0))
            + fb * ((1.0 - fc) * at(c0, b1) + fc * at(c1, b1));
        v.is_finite().then_some(v)
    }

    /// Whether `other` covers the same cells (same size, origin and spacing).
    pub fn same_grid(&self, other: &Raster) -> bool {
        let close = |a: Real, b: Real| (a - b).abs() <= 1e-9 * self.cell;
        self.ncols == other.ncols
            && self.nrows == other.nrows
            && close(self.x0, other.x0)
            && close(self.y0, other.y0)
            && close(self.cell, other.cell)
    }

    /// Reads a raster, by its extension: `.asc` or `.tif`/`.tiff`.
    pub fn read(path: &Path) -> Result<Raster, RasterError> {
        match Format::of(path) {
            Some(Format::Ascii) => Self::read_ascii(path),
            Some(Format::GeoTiff) => geotiff::read(path),
            None => Err(RasterError {
                path: path.to_path_buf(),
                problem: UNKNOWN_FORMAT.into(),
            }),
        }
    }

    /// Writes the raster in the format its extension names (atomically).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        match Format::of(path) {
            Some(Format::Ascii) => self.write_ascii(path),
            Some(Format::GeoTiff) => geotiff::write(self, path),
            None => Err(std::io::Error::other(format!(
                "{}: {UNKNOWN_FORMAT}",
                path.display()
            ))),
        }
    }

    /// Reads an ESRI ASCII grid.
    pub fn read_ascii(path: &Path) -> Result<Raster, RasterError> {
        let fail = |problem: String| RasterError {
            path: path.to_path_buf(),
            problem,
        };
        let text = std::fs::read_to_string(path).map_err(|e| fail(format!("cannot read: {e}")))?;
        parse_ascii(&text).map_err(fail)
    }

    /// Writes the raster as an ESRI ASCII grid (atomically).
    pub fn write_ascii(&self, path: &Path) -> std::io::Result<()> {
        let mut text = format!(
            "ncols {}\nnrows {}\nxllcorner {}\nyllcorner {}\ncellsize {}\nNODATA_value {}\n",
            self.ncols, self.nrows, self.x0, self.y0, self.cell, self.nodata
        );
        for row in self.values.chunks(self.ncols) {
            let mut line = String::new();
            for (k, v) in row.iter().enumerate() {
                let v = if v.is_nan() { self.nodata } else { *v };
                let sep = if k == 0 { "" } else { " " };
                let _ = write!(line, "{sep}{v}");
            }
            text += &line;
            text.push('\n');
        }
        atomic_write(path, |w| w.write_all(text.as_bytes()))
    }
}

const UNKNOWN_FORMAT: &str =
    "unknown raster format; expected an ESRI ASCII grid (.asc) or a GeoTIFF (.tif, .tiff)";

/// The raster formats, by file extension.
enum Format {
    Ascii,
    GeoTiff,
}

impl Format {
    fn of(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "asc" => Some(Format::Ascii),
            "tif" | "tiff" => Some(Format::GeoTiff),
            _ => None,
        }
    }
}

/// The header keys, in the file's order, and whether each must be there.
const KEYS: [(&str, bool); 6] = [
    ("ncols", true),
    ("nrows", true),
    ("xll", true),
    ("yll", true),
    ("cellsize", true),
    ("nodata_value", false),
];

/// The most cells a raster may have: 2^28 (2 GiB of values), a DEM of
/// 16,384 x 16,384 cells; a larger one is refused before anything is
/// allocated.
pub const MAX_CELLS: usize = 1 << 28;

/// The cell count `ncols x nrows`, refused when it exceeds `MAX_CELLS` or
/// the `available` values the file can hold (its size bounds them: a value
/// takes at least a digit and a separator in text, or a byte in a binary
/// file), before anything is allocated.
pub(crate) fn cells(ncols: usize, nrows: usize, available: usize) -> Result<usize, String> {
    let n = ncols.checked_mul(nrows).filter(|&n| n <= MAX_CELLS).ok_or_else(|| {
        format!(
            "ncols x nrows = {ncols} x {nrows} is more than the {MAX_CELLS} cells a raster may have"
        )
    })?;
    if n > available {
        return Err(format!(
            "ncols x nrows = {ncols} x {nrows} = {n} cells, but the file is too short to hold \
             more than {available} values (a truncated or mismatched file)"
        ));
    }
    Ok(n)
}

/// Parses the text of an ESRI ASCII grid; the error says what is wrong.
pub fn parse_ascii(text: &str) -> Result<Raster, String> {
    let mut tokens = text.split_whitespace().peekable();
    let mut header: [Option<Real>; 6] = [None; 6];
    let mut centred = [false; 2];
    while let Some(&key) = tokens.peek() {
        if key.parse::<Real>().is_ok() {
            break; // the data begin
        }
        tokens.next();
        let lower = key.to_ascii_lowercase();
        let (slot, centre) = match lower.as_str() {
            "ncols" => (0, false),
            "nrows" => (1, false),
            "xllcorner" => (2, false),
            "xllcenter" => (2, true),
            "yllcorner" => (3, false),
            "yllcenter" => (3, true),
            "cellsize" => (4, false),
            "nodata_value" => (5, false),
            _ => {
                return Err(format!(
                    "unknown header key `{key}` (expected ncols, nrows, xllcorner or \
                     xllcenter, yllcorner or yllcenter, cellsize, NODATA_value)"
                ));
            }
        };
        if slot == 2 || slot == 3 {
            centred[slot - 2] = centre;
        }
        let value = tokens
            .next()
            .and_then(|v| v.parse::<Real>().ok())
            .ok_or_else(|| format!("header key `{key}` has no number after it"))?;
        header[slot] = Some(value);
    }
    for (slot, (name, required)) in KEYS.iter().enumerate() {
        if *required && header[slot].is_none() {
            let name = match *name {
                "xll" => "xllcorner (or xllcenter)",
                "yll" => "yllcorner (or yllcenter)",
                n => n,
            };
            return Err(format!("the header has no `{name}`"));
        }
    }
    let count = |slot: usize, name: &str| {
        let v = header[slot].expect("checked");
        if v >= 1.0 && v.fract() == 0.0 {
            Ok(v as usize)
        } else {
            Err(format!(
                "`{name}` is {v}; expected a whole number of at least 1"
            ))
        }
    };
    let (ncols, nrows) = (count(0, "ncols")?, count(1, "nrows")?);
    let expected = cells(ncols, nrows, text.len() / 2 + 1)?;
    let cell = header[4].expect("checked");
    if !(cell > 0.0 && cell.is_finite()) {
        return Err(format!("`cellsize` is {cell}; expected a positive number"));
    }
    let half = |c: bool| if c { 0.5 * cell } else { 0.0 };
    let x0 = header[2].expect("checked") - half(centred[0]);
    let y0 = header[3].expect("checked") - half(centred[1]);
    if !(x0.is_finite() && y0.is_finite()) {
        return Err(format!(
            "the lower-left corner is ({x0}, {y0}); expected finite coordinates"
        ));
    }
    let nodata = header[5].unwrap_or(-9999.0);
    let mut values = Vec::with_capacity(expected);
    for token in tokens {
        let v: Real = token.parse().map_err(|_| {
            let k = values.len();
            format!(
                "`{token}` at row {}, column {} is not a number",
                k / ncols + 1,
                k % ncols + 1
            )
        })?;
        values.push(if v == nodata || !v.is_finite() {
            Real::NAN
        } else {
            v
        });
    }
    if values.len() != expected {
        return Err(format!(
            "holds {} values where ncols x nrows = {ncols} x {nrows} = {expected} \
             (a truncated or mismatched file)",
            values.len()
        ));
    }
    if values.iter().all(|v| v.is_nan()) {
        return Err(format!("every cell is no data ({nodata})"));
    }
    Ok(Raster {
        ncols,
        nrows,
        x0,
        y0,
        cell,
        values,
        nodata,
        geokeys: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "ncols 3\nNROWS 2\nxllcenter 10\nyllcorner 20\ncellsize 2\nnodata_value -1\n\
                         1 2 3\n4 -1 6\n";

    #[test]
    fn reads_the_header_the_values_and_no_data() {
        let r = parse_ascii(SMALL).unwrap();
        assert_eq!((r.ncols, r.nrows, r.cell), (3, 2, 2.0));
        // xllcenter is the centre of the lower-left cell: the corner is a half cell off.
        assert_eq!((r.x0, r.y0), (9.0, 20.0));
        assert_eq!(r.get(0, 2), 3.0);
        assert!(r.get(1, 1).is_nan());
        // The top row is the north: row 0's centre is the higher y.
        assert_eq!(r.centre(0, 0), (10.0, 23.0));
        assert_eq!(r.centre(1, 2), (14.0, 21.0));
    }

    /// Sampling is exact at cell centres, bilinear between them (exact for a
    /// plane), flat over the outer half cell, and None outside the grid or
    /// next to no data.
    #[test]
    fn samples_bilinearly_between_cell_centres() {
        // z = 2 x + 3 y on a 4 x 3 grid of 10 m cells from (100, 200).
        let (ncols, nrows, cell) = (4, 3, 10.0);
        let mut r = Raster {
            ncols,
            nrows,
            x0: 100.0,
            y0: 200.0,
            cell,
            values: vec![0.0; ncols * nrows],
            nodata: -9999.0,
            geokeys: None,
        };
        let plane = |x: Real, y: Real| 2.0 * x + 3.0 * y;
        for row in 0..nrows {
            for col in 0..ncols {
                let (x, y) = r.centre(row, col);
                r.values[row * ncols + col] = plane(x, y);
            }
        }
        for (x, y) in [
            (105.0, 205.0),
            (112.5, 221.0),
            (134.9, 224.99),
            (120.0, 210.0),
        ] {
            let v = r.sample(x, y).unwrap();
            assert!((v - plane(x, y)).abs() < 1e-9, "({x}, {y}): {v}");
        }
        // The outer half cell takes the edge centres' values.
        assert!((r.sample(101.0, 215.0).unwrap() - plane(105.0, 215.0)).abs() < 1e-9);
        assert_eq!(r.sample(99.0, 215.0), None);
        assert_eq!(r.sample(120.0, 230.5), None);
        r.values[5] = Real::NAN; // row 1, column 1: centre (115, 215)
        assert_eq!(r.sample(112.0, 212.0), None);
        assert!(r.sample(132.0, 228.0).is_some());
    }

    /// Both formats, chosen by the extension, give back what was written.
    #[test]
    fn writes_what_it_reads() {
        let r = parse_ascii(SMALL).unwrap();
        let dir = tempfile::tempdir().unwrap();
        for name in ["r.asc", "r.tif", "r.TIFF"] {
            let path = dir.path().join(name);
            r.write(&path).unwrap();
            let back = Raster::read(&path).unwrap();
            assert!(back.same_grid(&r), "{name}");
            assert_eq!(back.nodata, r.nodata);
            for (a, b) in back.values.iter().zip(&r.values) {
                assert!(a == b || (a.is_nan() && b.is_nan()));
            }
        }
        let e = Raster::read(&dir.path().join("r.png"))
            .unwrap_err()
            .to_string();
        assert!(e.ends_with("r.png: unknown raster format; expected an ESRI ASCII grid (.asc) or a GeoTIFF (.tif, .tiff)"), "{e}");
        assert!(r.write(&dir.path().join("r.txt")).is_err());
    }

    #[test]
    fn bad_grids_are_named_with_what_was_expected() {
        let cases = [
            (
                "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3 4 5",
                "holds 5 values where ncols x nrows = 3 x 2 = 6",
            ),
            (
                "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3 4 5 6 7",
                "holds 7 values",
            ),
            (
                "ncols 3\nnrows 2\nyllcorner 0\ncellsize 1\n1 2 3 4 5 6",
                "no `xllcorner (or xllcenter)`",
            ),
            (
                "ncols 2.5\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2",
                "`ncols` is 2.5; expected a whole number",
            ),
            (
                "ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 0\n1",
                "`cellsize` is 0; expected a positive number",
            ),
            (
                "ncols 1\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\nzscale 2\n1",
                "unknown header key `zscale`",
            ),
            (
                "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 x",
                "`x` at row 1, column 2 is not a number",
            ),
            (
                "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n-9999 -9999",
                "every cell is no data",
            ),
            ("ncols\n", "header key `ncols` has no number after it"),
            // Sizes are refused before anything is allocated (they panicked
            // on a capacity overflow, or aborted the process, before).
            (
                "ncols 1e19\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1",
                "more than the 268435456 cells a raster may have",
            ),
            (
                "ncols 100000\nnrows 100000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1",
                "more than the 268435456 cells",
            ),
            (
                "ncols 10000\nnrows 10000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1",
                "too short to hold more than",
            ),
            (
                "ncols 1\nnrows 1\nxllcorner nan\nyllcorner 0\ncellsize 1\n1",
                "expected finite coordinates",
            ),
        ];
        for (text, expected) in cases {
            let e = parse_ascii(text).unwrap_err();
            assert!(e.contains(expected), "{text:?}: {e}");
        }
        let e = Raster::read_ascii(Path::new("no/such/dem.asc")).unwrap_err();
        assert!(
            e.to_string().starts_with("no/such/dem.asc: cannot read"),
            "{e}"
        );
    }

    /// The Frank Slide DEM shipped with the case reads as its header says.
    #[test]
    fn reads_the_shipped_frank_slide_dem() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases/data/frank_slide/Frankslide_topography.asc");
        let r = Raster::read_ascii(&path).unwrap();
        assert_eq!(
            (r.ncols, r.nrows, r.x0, r.y0, r.cell),
            (201, 201, 20.0, 20.0, 20.0)
        );
        assert!((r.get(0, 0) - 1287.997).abs() < 1e-9);
        assert!(r.values.iter().all(|v| v.is_finite()));
        let pile = Raster::read_ascii(&path.with_file_name("Frankslide_pile.asc")).unwrap();
        assert!(pile.same_grid(&r));
    }
}
