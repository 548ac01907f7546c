//! Real terrain: rasters (DEMs, release thickness) read from and written to
//! the formats GIS tools use, and the boundary particles under a surface.
//! Wiring them into case files (terrain, release masses) is the next step
//! (issue 4).

pub mod geotiff;
pub mod particles;
pub mod raster;
