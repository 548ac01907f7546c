//! Real terrain: rasters (DEMs, release thickness) read from the formats GIS
//! tools write. Building terrain particles and release masses from them is
//! the next step (issue 4).

pub mod raster;
