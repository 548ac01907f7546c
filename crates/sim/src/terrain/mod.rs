//! Real terrain: rasters (DEMs, release thickness) read from and written to
//! the formats GIS tools use, fields over the plan (rasters, profiles), and
//! the bed of a field case (the terrain surface with the release mass on it
//! or cut out of it), basal friction over the map, and polygons over the plan (`outline`: friction zones, observed outlines). `scene::field`
//! builds the particles from them.

pub mod bed;
pub mod field;
pub mod friction_map;
pub mod outline;
pub mod raster;
