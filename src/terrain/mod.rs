//! Real terrain: rasters (DEMs, release thickness) read from and written to
//! the formats GIS tools use, fields over the plan (rasters, profiles), the
//! boundary particles under a surface, and the site of a field case (terrain
//! and release mass) built from its case keys.

pub mod field;
pub mod particles;
pub mod raster;
pub mod site;
