//! The frames of a run folder read back, one at a time: what `talus
//! animate` draws. Row k of `series.csv` was written with frame k
//! (`frames/frame_<k>.vtu` or `.csv`; the last one of a diverged run is
//! `frames/last_good`), so the series gives each frame its time whatever
//! the frame format. A frame holds the soil; the boundary's particles,
//! which do not move, are written once beside them (`frames/boundary.vtu`
//! or `.csv`, `boundary`); frames of runs before that hold both.

use super::csv::PARTICLE_HEADER;
use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use talus_solver::space::Real;

/// The particles of one frame, soil first, then boundary.
pub struct Frame {
    pub x: Vec<[Real; 3]>,
    pub v: Vec<[Real; 3]>,
    /// Accumulated deviatoric plastic strain.
    pub adps: Vec<Real>,
    pub soil: Vec<bool>,
}

impl Frame {
    /// The indices of the soil particles.
    pub fn soil(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.x.len()).filter(|&i| self.soil[i])
    }

    /// The speed of particle `i`.
    pub fn speed(&self, i: usize) -> Real {
        let [a, b, c] = self.v[i];
        (a * a + b * b + c * c).sqrt()
    }
}

/// The stem of the boundary's file in `frames/`.
pub const BOUNDARY: &str = "boundary";

/// The boundary's particles of the run in `dir` (`frames/boundary.vtu` or
/// `.csv`), where its frames have them apart.
pub fn boundary(dir: &Path) -> anyhow::Result<Option<Frame>> {
    ["vtu", "csv"]
        .map(|e| dir.join("frames").join(format!("{BOUNDARY}.{e}")))
        .into_iter()
        .find(|p| p.is_file())
        .map(|p| read(&p))
        .transpose()
}

/// The times and files of the frames in `dir`, in order.
pub fn list(dir: &Path) -> anyhow::Result<Vec<(Real, PathBuf)>> {
    let times = series_column(dir, "t")?;
    let last = times.len().saturating_sub(1);
    times
        .into_iter()
        .enumerate()
        .map(|(k, t)| {
            let mut names = vec![format!("frame_{k:04}")];
            if k == last {
                names.push("last_good".into());
            }
            names
                .iter()
                .flat_map(|n| ["vtu", "csv"].map(|e| dir.join("frames").join(format!("{n}.{e}"))))
                .find(|p| p.is_file())
                .map(|p| (t, p))
                .with_context(|| {
                    format!(
                        "{}: no frame {k} (frames/frame_{k:04}.vtu or .csv) for t = {t} s of series.csv",
                        dir.display()
                    )
                })
        })
        .collect()
}

/// The column `name` of `dir/series.csv`.
pub fn series_column(dir: &Path, name: &str) -> anyhow::Result<Vec<Real>> {
    let series = dir.join("series.csv");
    let text = std::fs::read_to_string(&series)
        .with_context(|| format!("{}: cannot read (not a run folder?)", series.display()))?;
    let mut lines = text.lines();
    let column = lines
        .next()
        .and_then(|h| h.split(',').position(|c| c == name))
        .with_context(|| format!("{}: no column `{name}`", series.display()))?;
    lines
        .enumerate()
        .map(|(k, line)| {
            line.split(',')
                .nth(column)
                .and_then(|v| v.parse().ok())
                .with_context(|| format!("{}: row {}: no `{name}`", series.display(), k + 1))
        })
        .collect()
}

/// Reads one frame, a binary VTU as `output::vtk` writes it or a CSV with
/// the columns of `final.csv`.
pub fn read(path: &Path) -> anyhow::Result<Frame> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let frame = if path.extension().is_some_and(|e| e == "vtu") {
        from_vtu(&bytes)
    } else {
        from_csv(&String::from_utf8_lossy(&bytes))
    };
    frame.with_context(|| format!("{}: not a talus frame", path.display()))
}

/// The arrays of a VTU with raw appended data: each `<DataArray ... Name=
/// offset=>` points at a u64 byte count and the little-endian values,
/// after the `_` that opens `<AppendedData>`.
fn from_vtu(bytes: &[u8]) -> anyhow::Result<Frame> {
    const OPEN: &[u8] = b"<AppendedData encoding=\"raw\">_";
    let start = bytes
        .windows(OPEN.len())
        .position(|w| w == OPEN)
        .context("no raw appended data")?;
    let header = std::str::from_utf8(&bytes[..start]).context("header not UTF-8")?;
    let data = &bytes[start + OPEN.len()..];
    let array = |name: &str| -> anyhow::Result<&[u8]> {
        let tag = header
            .lines()
            .find(|l| l.contains("<DataArray") && l.contains(&format!("Name=\"{name}\"")))
            .with_context(|| format!("no array `{name}`"))?;
        let offset: usize = attribute(tag, "offset")
            .and_then(|o| o.parse().ok())
            .with_context(|| format!("array `{name}`: no offset"))?;
        let truncated = || format!("array `{name}`: truncated");
        let from = offset.checked_add(8).with_context(truncated)?;
        let len = data
            .get(offset..from)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
            .with_context(truncated)?;
        let to = usize::try_from(len)
            .ok()
            .and_then(|l| from.checked_add(l))
            .with_context(truncated)?;
        data.get(from..to).with_context(truncated)
    };
    let f64s = |name: &str| -> anyhow::Result<Vec<Real>> {
        Ok(array(name)?
            .chunks_exact(8)
            .map(|b| Real::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect())
    };
    let triples = |name: &str| -> anyhow::Result<Vec<[Real; 3]>> {
        Ok(f64s(name)?
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect())
    };
    let frame = Frame {
        x: triples("points")?,
        v: triples("velocity")?,
        adps: f64s("adps")?,
        soil: array("soil")?.iter().map(|&b| b != 0).collect(),
    };
    let n = frame.x.len();
    if [frame.v.len(), frame.adps.len(), frame.soil.len()] != [n; 3] {
        bail!("arrays of different lengths");
    }
    Ok(frame)
}

/// The value of `key="..."` in an XML tag.
fn attribute<'a>(tag: &'a str, key: &str) -> Option<&'a str> {
    let from = tag.find(&format!(" {key}=\""))? + key.len() + 3;
    tag[from..].split('"').next()
}

fn from_csv(text: &str) -> anyhow::Result<Frame> {
    let mut lines = text.lines();
    if lines.next() != Some(PARTICLE_HEADER) {
        bail!("the header is not `{PARTICLE_HEADER}`");
    }
    let mut frame = Frame {
        x: Vec::new(),
        v: Vec::new(),
        adps: Vec::new(),
        soil: Vec::new(),
    };
    for (k, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        let number = |c: usize| -> anyhow::Result<Real> {
            cells
                .get(c)
                .and_then(|s| s.parse().ok())
                .with_context(|| format!("row {}: column {} is not a number", k + 2, c + 1))
        };
        frame.x.push([number(0)?, number(1)?, number(2)?]);
        frame.v.push([number(3)?, number(4)?, number(5)?]);
        frame.adps.push(number(14)?);
        frame.soil.push(cells.get(16) == Some(&"soil"));
    }
    Ok(frame)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::Row;
    use crate::output::csv::write_particles;
    use crate::output::vtk::write_vtu;

    fn rows() -> Vec<Row> {
        (0..5)
            .map(|k| {
                let f = k as Real;
                Row {
                    x: [f, -0.5 * f, 1e-3 * f],
                    v: [0.1 * f, 0.0, -f],
                    rho: 2000.0,
                    p: f,
                    s: [f; 6],
                    adps: 0.01 * f,
                    material: 0,
                    soil: k < 3,
                }
            })
            .collect()
    }

    /// A frame read back holds what was written, from either format.
    #[test]
    fn frames_read_back_as_written() {
        let dir = tempfile::tempdir().unwrap();
        let (vtu, csv) = (dir.path().join("f.vtu"), dir.path().join("f.csv"));
        write_vtu(&vtu, || rows().into_iter()).unwrap();
        write_particles(&csv, rows().into_iter()).unwrap();
        for path in [vtu, csv] {
            let f = read(&path).unwrap();
            let want = rows();
            assert_eq!(f.x, want.iter().map(|r| r.x).collect::<Vec<_>>());
            assert_eq!(f.v, want.iter().map(|r| r.v).collect::<Vec<_>>());
            assert_eq!(f.adps, want.iter().map(|r| r.adps).collect::<Vec<_>>());
            assert_eq!(f.soil().collect::<Vec<_>>(), vec![0, 1, 2]);
            assert_eq!(f.speed(4), (0.16 + 16.0 as Real).sqrt());
        }
    }

    /// A truncated VTU is an error naming the file, not a panic.
    #[test]
    fn a_truncated_frame_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.vtu");
        write_vtu(&path, || rows().into_iter()).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 40]).unwrap();
        let e = format!("{:#}", read(&path).err().unwrap());
        assert!(e.contains("f.vtu") && e.contains("truncated"), "{e}");
    }

    /// Frame k is listed with row k's time; a diverged run's last frame is `last_good`.
    #[test]
    fn frames_are_listed_at_the_series_times() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir(d.join("frames")).unwrap();
        std::fs::write(d.join("series.csv"), "t,step\n0,0\n0.5,10\n0.7,14\n").unwrap();
        for name in ["frame_0000.vtu", "frame_0001.csv", "last_good.vtu"] {
            std::fs::write(d.join("frames").join(name), "").unwrap();
        }
        let listed = list(d).unwrap();
        let names: Vec<(Real, String)> = listed
            .iter()
            .map(|(t, p)| (*t, p.file_name().unwrap().to_string_lossy().into_owned()))
            .collect();
        assert_eq!(
            names,
            vec![
                (0.0, "frame_0000.vtu".into()),
                (0.5, "frame_0001.csv".into()),
                (0.7, "last_good.vtu".into())
            ]
        );
        std::fs::remove_file(d.join("frames/frame_0001.csv")).unwrap();
        let e = format!("{:#}", list(d).err().unwrap());
        assert!(e.contains("no frame 1") && e.contains("t = 0.5"), "{e}");
    }
}
