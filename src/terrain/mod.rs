//! Real terrain: rasters (DEMs, release thickness) read from and written to
//! the formats GIS tools use. Building terrain particles and release masses
//! from them is the next step (issue 4).

pub mod geotiff;
pub mod raster;
