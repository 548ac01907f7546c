//! GeoTIFF rasters (one band, north up), read and written with the `tiff`
//! crate; the georeference is decoded here: `ModelPixelScale` (cell size),
//! `ModelTiepoint` (the map position of a pixel corner, or of its centre
//! when the GeoKey `GTRasterTypeGeoKey` says PixelIsPoint), `GDAL_NODATA`.
//! The GeoKey directory and its parameter tags (the coordinate reference
//! system) are kept as they are and written back, so that an output raster
//! carries the DEM's georeference.

use super::{Raster, RasterError};
use std::path::Path;
use talus_solver::space::Real;
use tiff::decoder::{Decoder, DecodingResult};
use tiff::encoder::{TiffEncoder, colortype::Gray64Float};
use tiff::tags::Tag;

/// The GeoKey directory and its parameters, as read (u16 keys, f64 and
/// ASCII parameters).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GeoKeys {
    pub directory: Vec<u16>,
    pub doubles: Vec<f64>,
    pub ascii: String,
}

/// The GeoKey that says whether tiepoints refer to pixel corners (1,
/// PixelIsArea, the default) or pixel centres (2, PixelIsPoint).
const RASTER_TYPE_KEY: u16 = 1025;

impl GeoKeys {
    /// The value of a GeoKey stored in the directory itself.
    fn short(&self, key: u16) -> Option<u16> {
        self.directory
            .get(4..)?
            .chunks_exact(4)
            .find(|e| e[0] == key && e[1] == 0)
            .map(|e| e[3])
    }

    /// The EPSG code of the coordinate reference system: the projected one
    /// (ProjectedCSTypeGeoKey, 3072), else the geographic one
    /// (GeographicTypeGeoKey, 2048); None when neither is a code (32767
    /// is "user-defined").
    pub fn epsg(&self) -> Option<u16> {
        [3072, 2048]
            .into_iter()
            .filter_map(|k| self.short(k))
            .find(|&code| code != 0 && code != 32767)
    }
}

/// Reads a GeoTIFF.
pub fn read(path: &Path) -> Result<Raster, RasterError> {
    let fail = |problem: String| RasterError {
        path: path.to_path_buf(),
        problem,
    };
    let file = std::fs::File::open(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    let mut tiff = Decoder::new(std::io::BufReader::new(file))
        .map_err(|e| fail(format!("not a readable TIFF ({e})")))?;
    let (ncols, nrows) = tiff
        .dimensions()
        .map_err(|e| fail(format!("no image size ({e})")))?;
    // Compression lets a short file hold many cells: only the stated limit
    // bounds them (the tiff crate also limits its decoding buffer).
    super::cells(ncols as usize, nrows as usize, usize::MAX).map_err(fail)?;
    if tiff
        .find_tag(Tag::ModelTransformationTag)
        .ok()
        .flatten()
        .is_some()
    {
        return Err(fail(
            "the grid is georeferenced by a transformation matrix (rotated or sheared); \
             expected a north-up grid (ModelPixelScale and ModelTiepoint)"
                .into(),
        ));
    }
    let scale = tiff.get_tag_f64_vec(Tag::ModelPixelScaleTag).map_err(|_| {
        fail("no ModelPixelScale tag: the file has no georeference (expected a GeoTIFF)".into())
    })?;
    let tie = tiff.get_tag_f64_vec(Tag::ModelTiepointTag).map_err(|_| {
        fail("no ModelTiepoint tag: the file has no georeference (expected a GeoTIFF)".into())
    })?;
    if scale.len() < 2 || tie.len() < 6 {
        return Err(fail(format!(
            "ModelPixelScale has {} values and ModelTiepoint {}; expected 3 and 6",
            scale.len(),
            tie.len()
        )));
    }
    let (sx, sy) = (scale[0], scale[1]);
    if !(sx > 0.0 && (sx - sy).abs() <= 1e-9 * sx) {
        return Err(fail(format!(
            "cells of {sx} x {sy}; expected square cells of positive size"
        )));
    }
    let geokeys = GeoKeys {
        directory: tiff
            .get_tag_u16_vec(Tag::GeoKeyDirectoryTag)
            .unwrap_or_default(),
        doubles: tiff
            .get_tag_f64_vec(Tag::GeoDoubleParamsTag)
            .unwrap_or_default(),
        ascii: tiff
            .get_tag_ascii_string(Tag::GeoAsciiParamsTag)
            .unwrap_or_default(),
    };
    let centre = geokeys.short(RASTER_TYPE_KEY) == Some(2);
    let half = if centre { 0.5 * sx } else { 0.0 };
    // The tiepoint (i, j) in raster space maps to (x, y): the top-left corner
    // of the grid is at (x - i sx, y + j sy).
    let x0 = tie[3] - tie[0] * sx - half;
    let top = tie[4] + tie[1] * sy + half;
    let nodata = match tiff.get_tag_ascii_string(Tag::GdalNodata) {
        Ok(s) => Some(
            s.trim()
                .trim_end_matches('\0')
                .parse::<Real>()
                .map_err(|_| fail(format!("GDAL_NODATA is `{s}`; expected a number")))?,
        ),
        Err(_) => None,
    };
    let image = tiff
        .read_image()
        .map_err(|e| fail(format!("cannot decode the image ({e}); truncated?")))?;
    let values: Vec<Real> = match image {
        DecodingResult::F32(v) => v.into_iter().map(Real::from).collect(),
        DecodingResult::F64(v) => v,
        DecodingResult::I16(v) => v.into_iter().map(Real::from).collect(),
        DecodingResult::U16(v) => v.into_iter().map(Real::from).collect(),
        DecodingResult::I32(v) => v.into_iter().map(Real::from).collect(),
        DecodingResult::U32(v) => v.into_iter().map(Real::from).collect(),
        DecodingResult::U8(v) => v.into_iter().map(Real::from).collect(),
        _ => {
            return Err(fail(
                "unsupported sample type; expected integers or floats".into(),
            ));
        }
    };
    let (ncols, nrows) = (ncols as usize, nrows as usize);
    if values.len() != ncols * nrows {
        return Err(fail(format!(
            "holds {} samples for a {ncols} x {nrows} grid; expected one band",
            values.len()
        )));
    }
    let nodata_value = nodata.unwrap_or(-9999.0);
    let values: Vec<Real> = values
        .into_iter()
        .map(|v| {
            if Some(v) == nodata || !v.is_finite() {
                Real::NAN
            } else {
                v
            }
        })
        .collect();
    if values.iter().all(|v| v.is_nan()) {
        return Err(fail(format!("every cell is no data ({nodata_value})")));
    }
    Ok(Raster {
        ncols,
        nrows,
        x0,
        y0: top - nrows as Real * sy,
        cell: sx,
        values,
        nodata: nodata_value,
        geokeys: Some(geokeys),
    })
}

/// Writes a raster as a 64-bit float GeoTIFF with its georeference
/// (corner tiepoint; the GeoKeys it was read with, or none).
pub fn write(raster: &Raster, path: &Path) -> std::io::Result<()> {
    let io = |e: tiff::TiffError| std::io::Error::other(e.to_string());
    talus_solver::files::atomic_write(path, |w| {
        let mut buffer = std::io::Cursor::new(Vec::new());
        {
            let mut tiff = TiffEncoder::new(&mut buffer).map_err(io)?;
            let mut image = tiff
                .new_image::<Gray64Float>(raster.ncols as u32, raster.nrows as u32)
                .map_err(io)?;
            let top = raster.y0 + raster.nrows as Real * raster.cell;
            let dir = image.encoder();
            dir.write_tag(
                Tag::ModelPixelScaleTag,
                &[raster.cell, raster.cell, 0.0][..],
            )
            .map_err(io)?;
            dir.write_tag(
                Tag::ModelTiepointTag,
                &[0.0, 0.0, 0.0, raster.x0, top, 0.0][..],
            )
            .map_err(io)?;
            dir.write_tag(Tag::GdalNodata, raster.nodata.to_string().as_str())
                .map_err(io)?;
            if let Some(keys) = &raster.geokeys {
                let mut directory = keys.directory.clone();
                // The tiepoint written is a corner: say PixelIsArea.
                if let Some(e) = directory
                    .get_mut(4..)
                    .and_then(|d| d.chunks_exact_mut(4).find(|e| e[0] == RASTER_TYPE_KEY))
                {
                    e[3] = 1;
                }
                if !directory.is_empty() {
                    dir.write_tag(Tag::GeoKeyDirectoryTag, &directory[..])
                        .map_err(io)?;
                }
                if !keys.doubles.is_empty() {
                    dir.write_tag(Tag::GeoDoubleParamsTag, &keys.doubles[..])
                        .map_err(io)?;
                }
                if !keys.ascii.is_empty() {
                    dir.write_tag(Tag::GeoAsciiParamsTag, keys.ascii.as_str())
                        .map_err(io)?;
                }
            }
            let data: Vec<f64> = raster
                .values
                .iter()
                .map(|&v| if v.is_nan() { raster.nodata } else { v })
                .collect();
            image.write_data(&data).map_err(io)?;
        }
        w.write_all(buffer.get_ref())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> Raster {
        Raster {
            ncols: 3,
            nrows: 2,
            x0: 361_015.5,
            y0: 70_223.25,
            cell: 10.0,
            values: vec![1.0, 2.0, f64::NAN, 4.0, 5.0, 6.5],
            nodata: -9999.0,
            geokeys: Some(GeoKeys {
                // Version 1.1.0, two keys: GTModelType projected (1024 = 1),
                // GTRasterType PixelIsArea (1025 = 1).
                directory: vec![1, 1, 0, 2, 1024, 0, 1, 1, 1025, 0, 1, 1],
                doubles: vec![],
                ascii: String::new(),
            }),
        }
    }

    #[test]
    fn writes_and_reads_back_values_georeference_and_no_data() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("dem.tif");
        let r = small();
        write(&r, &path).unwrap();
        let back = read(&path).unwrap();
        assert!(back.same_grid(&r), "{back:?}");
        assert_eq!(back.nodata, r.nodata);
        assert_eq!(back.geokeys, r.geokeys);
        for (a, b) in back.values.iter().zip(&r.values) {
            assert!(a == b || (a.is_nan() && b.is_nan()), "{a} vs {b}");
        }
    }

    #[test]
    fn epsg_code_from_the_projected_or_geographic_key() {
        let keys = |entries: &[u16]| GeoKeys {
            directory: [&[1, 1, 0, (entries.len() / 4) as u16][..], entries].concat(),
            ..GeoKeys::default()
        };
        assert_eq!(
            keys(&[1024, 0, 1, 1, 3072, 0, 1, 32611]).epsg(),
            Some(32611)
        );
        assert_eq!(keys(&[2048, 0, 1, 4326]).epsg(), Some(4326));
        assert_eq!(keys(&[3072, 0, 1, 32767]).epsg(), None);
        assert_eq!(small().geokeys.unwrap().epsg(), None);
    }

    #[test]
    fn a_pixel_is_point_tiepoint_is_a_cell_centre() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("point.tif");
        let mut r = small();
        // Written by hand: the tiepoint at the top-left cell's centre, PixelIsPoint.
        let mut buffer = std::io::Cursor::new(Vec::new());
        {
            let mut tiff = TiffEncoder::new(&mut buffer).unwrap();
            let mut image = tiff.new_image::<Gray64Float>(3, 2).unwrap();
            let top = r.y0 + 2.0 * r.cell;
            let e = image.encoder();
            e.write_tag(Tag::ModelPixelScaleTag, &[10.0, 10.0, 0.0][..])
                .unwrap();
            e.write_tag(
                Tag::ModelTiepointTag,
                &[0.0, 0.0, 0.0, r.x0 + 5.0, top - 5.0, 0.0][..],
            )
            .unwrap();
            e.write_tag(Tag::GeoKeyDirectoryTag, &[1u16, 1, 0, 1, 1025, 0, 1, 2][..])
                .unwrap();
            image
                .write_data(&[1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0])
                .unwrap();
        }
        std::fs::write(&path, buffer.get_ref()).unwrap();
        let back = read(&path).unwrap();
        r.values = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        assert!(back.same_grid(&r), "{back:?}");
    }

    #[test]
    fn bad_files_are_named_with_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        let plain = dir.path().join("plain.tif");
        {
            let file = std::fs::File::create(&plain).unwrap();
            let mut tiff = TiffEncoder::new(file).unwrap();
            tiff.write_image::<Gray64Float>(2, 1, &[1.0, 2.0]).unwrap();
        }
        let e = read(&plain).unwrap_err().to_string();
        assert!(e.contains("plain.tif: no ModelPixelScale tag"), "{e}");
        let junk = dir.path().join("junk.tif");
        std::fs::write(&junk, b"not a tiff at all").unwrap();
        let e = read(&junk).unwrap_err().to_string();
        assert!(e.contains("junk.tif: not a readable TIFF"), "{e}");
        let good = dir.path().join("good.tif");
        write(&small(), &good).unwrap();
        let bytes = std::fs::read(&good).unwrap();
        let cut = dir.path().join("cut.tif");
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        let e = read(&cut).unwrap_err().to_string();
        assert!(e.contains("cut.tif:"), "{e}");
        let e = read(&dir.path().join("missing.tif"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.tif: cannot read"), "{e}");
    }
}
