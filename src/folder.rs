//! A finished run folder read back: what `talus compare` and `talus sweep`
//! need of a field run (its summary, the hazard rasters on the DEM's grid,
//! the DEM itself), from the files the run wrote and nothing else, so that a
//! folder written by any earlier `talus run` (or moved off a cluster) can be
//! compared.

use anyhow::{Context, bail};
use serde_json::Value;
use std::path::{Path, PathBuf};
use talus_sim::terrain::raster::Raster;
use talus_solver::space::Real;

/// The hazard maps of a 3D field run, each on the DEM's grid, with zero
/// (not no data) where the flow never was.
pub struct FieldRun {
    pub dir: PathBuf,
    /// `summary.json` as written.
    pub summary: serde_json::Value,
    /// The terrain's heights (the DEM named by the run's `terrain.dem`).
    pub ground: Raster,
    /// The raster extension the run wrote (`asc`, `tif`).
    pub extension: String,
    /// Final deposit thickness, m.
    pub deposit: Vec<Real>,
    /// Depth at t = 0 (the release thickness), m.
    pub release: Vec<Real>,
    pub max_depth: Vec<Real>,
    pub max_speed: Vec<Real>,
    /// The depth taken from the erodible layer (`erosion_depth`), m; None
    /// without an `[erodible]` layer.
    pub erosion: Option<Vec<Real>>,
    /// The maximum dynamic pressure, kPa; None in a run of a talus from
    /// before it was written.
    pub max_pressure: Option<Vec<Real>>,
    /// `output.depth_threshold` of the run, m.
    pub threshold: Real,
    /// The top of the source (x, y, z).
    pub source_top: [Real; 3],
}

/// Reads `DIR/summary.json`.
pub fn read_summary(dir: &Path) -> anyhow::Result<serde_json::Value> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "{}: cannot read (not a finished run folder?)",
            path.display()
        )
    })?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a talus summary", path.display()))
}

/// Reads `DIR/summary.json` and the case it ran (its `settings`).
pub fn read_case(dir: &Path) -> anyhow::Result<(serde_json::Value, talus_sim::case::Case)> {
    let summary = read_summary(dir)?;
    let case = serde_json::from_value(summary["settings"].clone()).with_context(|| {
        format!(
            "{}: `settings` is not a case",
            dir.join("summary.json").display()
        )
    })?;
    Ok((summary, case))
}

impl FieldRun {
    /// Reads the field run in `dir`; `dem` replaces the DEM path the run's
    /// settings name (relative to where the run was started).
    pub fn read(dir: &Path, dem: Option<&Path>) -> anyhow::Result<FieldRun> {
        let summary = read_summary(dir)?;
        let at = |key: &str| format!("{}: `{key}`", dir.join("summary.json").display());
        let field = &summary["field"];
        if !field.is_object() {
            bail!(
                "{}: not a field run (summary.json has no `field`): compare and ensemble maps \
                 need the hazard rasters of a field case",
                dir.display()
            );
        }
        if summary["dimension"].as_u64() != Some(3) {
            bail!(
                "{}: a 2D field run; compare and ensemble maps work on the rasters of 3D runs",
                dir.display()
            );
        }
        let threshold = field["depth_threshold_m"]
            .as_f64()
            .with_context(|| at("field.depth_threshold_m"))?;
        let source_top = triple(&field["source_top"]).with_context(|| at("field.source_top"))?;
        let dem_path = match dem {
            Some(p) => p.to_path_buf(),
            None => PathBuf::from(
                summary["settings"]["terrain"]["dem"]
                    .as_str()
                    .with_context(|| at("settings.terrain.dem"))?,
            ),
        };
        if !dem_path.is_file() {
            bail!(
                "{}: the run's DEM (summary.json settings.terrain.dem, relative to where the run \
                 was started) is not there; run from that folder or give --dem FILE",
                dem_path.display()
            );
        }
        let ground = Raster::read(&dem_path)?;
        let extension = ["asc", "tif"]
            .into_iter()
            .find(|e| dir.join(format!("deposit_thickness.{e}")).is_file())
            .with_context(|| {
                format!(
                    "{}: no deposit_thickness.asc or .tif (did the run complete?)",
                    dir.display()
                )
            })?
            .to_string();
        let map = |stem: &str| -> anyhow::Result<Vec<Real>> {
            let path = dir.join(format!("{stem}.{extension}"));
            if !path.is_file() {
                bail!(
                    "{}: missing (a run of an earlier talus, or one that did not complete: \
                     rerun the case)",
                    path.display()
                );
            }
            let r = Raster::read(&path)?;
            if !r.same_grid(&ground) {
                bail!(
                    "{}: not on the grid of the DEM {}",
                    path.display(),
                    dem_path.display()
                );
            }
            Ok(r.values
                .into_iter()
                .map(|v| if v.is_finite() { v } else { 0.0 })
                .collect())
        };
        Ok(FieldRun {
            deposit: map("deposit_thickness")?,
            release: map("release_thickness")?,
            max_depth: map("max_depth")?,
            max_speed: map("max_speed")?,
            max_pressure: (dir.join(format!("max_pressure.{extension}")).is_file())
                .then(|| map("max_pressure"))
                .transpose()?,
            erosion: (dir.join(format!("erosion_depth.{extension}")).is_file())
                .then(|| map("erosion_depth"))
                .transpose()?,
            dir: dir.to_path_buf(),
            summary,
            ground,
            extension,
            threshold,
            source_top,
        })
    }

    /// The area of one cell, m^2.
    pub fn cell_area(&self) -> Real {
        self.ground.cell * self.ground.cell
    }
}

fn triple(v: &serde_json::Value) -> Option<[Real; 3]> {
    let a = v.as_array()?;
    Some([
        a.first()?.as_f64()?,
        a.get(1)?.as_f64()?,
        a.get(2)?.as_f64()?,
    ])
}

/// Every number in `v` with its dotted path after `prefix` (arrays of
/// named objects by their name, other arrays left out).
pub fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, Real)>) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Number(n) => out.push((prefix.to_string(), n.as_f64().unwrap_or(Real::NAN))),
        Value::Object(map) => {
            for (k, x) in map {
                flatten(&join(k), x, out);
            }
        }
        Value::Array(items) => {
            for x in items {
                if let Some(name) = x["name"].as_str() {
                    flatten(&join(name), x, out);
                }
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flatten_names_nested_numbers() {
        let v: Value =
            serde_json::json!({"a": 1.5, "b": {"c": 2}, "g": [{"name": "x", "d": 3}], "s": "no"});
        let mut out = Vec::new();
        flatten("", &v, &mut out);
        assert_eq!(
            out,
            vec![
                ("a".into(), 1.5),
                ("b.c".into(), 2.0),
                ("g.x.d".into(), 3.0)
            ]
        );
    }
}
