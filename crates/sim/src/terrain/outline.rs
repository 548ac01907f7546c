//! Observed outlines: polygons in map coordinates from GeoJSON (`Polygon`,
//! `MultiPolygon`, a `Feature` or `FeatureCollection` of them; holes
//! honoured) or from a CSV of vertices (`x,y` per line, an optional header,
//! one ring), and their cells on a grid.
//!
//! Read with serde_json rather than a GeoJSON crate: only the coordinate
//! arrays of two geometry types are needed, and every problem is reported
//! with the file and what was expected.

use crate::terrain::raster::Raster;
use serde_json::Value;
use std::path::Path;
use talus_solver::space::Real;

/// A closed ring of vertices (the last joined to the first).
pub type Ring = Vec<[Real; 2]>;

/// Polygons, each an outer ring and its holes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outline {
    pub polygons: Vec<Vec<Ring>>,
}

impl Outline {
    /// Reads `path`: `.geojson` or `.json` as GeoJSON, anything else as a CSV of vertices.
    pub fn read(path: &Path) -> Result<Outline, String> {
        let fail = |m: String| format!("{}: {m}", path.display());
        let text = std::fs::read_to_string(path).map_err(|e| fail(format!("cannot read: {e}")))?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let outline = if ext == "geojson" || ext == "json" {
            parse_geojson(&text)
        } else {
            parse_csv(&text)
        }
        .map_err(fail)?;
        Ok(outline)
    }

    /// Whether plan point (x, y) lies inside any polygon (the even-odd rule
    /// over a polygon's rings, so a hole's inside is outside; the union of
    /// the polygons).
    pub fn contains(&self, x: Real, y: Real) -> bool {
        self.polygons
            .iter()
            .any(|rings| rings.iter().filter(|r| crosses(r, x, y)).count() % 2 == 1)
    }

    /// Which cells of `grid` have their centre inside.
    pub fn cells(&self, grid: &Raster) -> Vec<bool> {
        (0..grid.nrows * grid.ncols)
            .map(|k| {
                let (x, y) = grid.centre(k / grid.ncols, k % grid.ncols);
                self.contains(x, y)
            })
            .collect()
    }
}

/// Whether a ray from (x, y) towards +x crosses `ring` an odd number of times.
fn crosses(ring: &Ring, x: Real, y: Real) -> bool {
    let mut inside = false;
    let n = ring.len();
    for k in 0..n {
        let ([xa, ya], [xb, yb]) = (ring[k], ring[(k + 1) % n]);
        if (ya > y) != (yb > y) && x < xa + (y - ya) * (xb - xa) / (yb - ya) {
            inside = !inside;
        }
    }
    inside
}

fn parse_csv(text: &str) -> Result<Outline, String> {
    let mut ring = Ring::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let numbers: Option<Vec<Real>> = fields.iter().map(|f| f.parse().ok()).collect();
        match numbers {
            Some(v) if v.len() >= 2 && v[0].is_finite() && v[1].is_finite() => {
                ring.push([v[0], v[1]])
            }
            _ if ring.is_empty() && k == 0 => {} // a header
            _ => {
                return Err(format!(
                    "line {}: expected two numbers `x,y`, found `{line}`",
                    k + 1
                ));
            }
        }
    }
    let ring = closed(ring).map_err(|m| format!("the vertices: {m}"))?;
    Ok(Outline {
        polygons: vec![vec![ring]],
    })
}

/// A ring without its closing repeat, with at least three vertices.
fn closed(mut ring: Ring) -> Result<Ring, String> {
    if ring.len() > 1 && ring.first() == ring.last() {
        ring.pop();
    }
    if ring.len() < 3 {
        return Err(format!(
            "{} vertices, expected at least 3 (a polygon)",
            ring.len()
        ));
    }
    Ok(ring)
}

fn parse_geojson(text: &str) -> Result<Outline, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let mut out = Outline::default();
    collect(&v, &mut out)?;
    if out.polygons.is_empty() {
        return Err("no Polygon or MultiPolygon geometry".into());
    }
    Ok(out)
}

/// Adds the polygons of a GeoJSON object (geometry, feature or collection).
fn collect(v: &Value, out: &mut Outline) -> Result<(), String> {
    let kind = v["type"].as_str().unwrap_or("");
    match kind {
        "FeatureCollection" => {
            let features = v["features"]
                .as_array()
                .ok_or("a FeatureCollection without `features`")?;
            features.iter().try_for_each(|f| collect(f, out))
        }
        "Feature" => match &v["geometry"] {
            Value::Null => Ok(()),
            g => collect(g, out),
        },
        "GeometryCollection" => v["geometries"]
            .as_array()
            .ok_or("a GeometryCollection without `geometries`")?
            .iter()
            .try_for_each(|g| collect(g, out)),
        "Polygon" => {
            out.polygons.push(polygon(&v["coordinates"])?);
            Ok(())
        }
        "MultiPolygon" => {
            let polygons = v["coordinates"]
                .as_array()
                .ok_or("a MultiPolygon without `coordinates`")?;
            for p in polygons {
                out.polygons.push(polygon(p)?);
            }
            Ok(())
        }
        "Point" | "MultiPoint" | "LineString" | "MultiLineString" => Err(format!(
            "a {kind} geometry; expected polygons (an outline encloses an area)"
        )),
        other => Err(format!(
            "`type` is `{other}`; expected Polygon, MultiPolygon, Feature or FeatureCollection"
        )),
    }
}

/// The rings of a GeoJSON polygon's `coordinates`.
fn polygon(coordinates: &Value) -> Result<Vec<Ring>, String> {
    let rings = coordinates
        .as_array()
        .ok_or("polygon `coordinates`: expected an array of rings")?;
    rings
        .iter()
        .map(|r| {
            let points = r
                .as_array()
                .ok_or("a ring: expected an array of positions")?;
            let ring = points
                .iter()
                .map(|p| match (p[0].as_f64(), p[1].as_f64()) {
                    (Some(x), Some(y)) if x.is_finite() && y.is_finite() => Ok([x, y]),
                    _ => Err(format!("a position `{p}`: expected [x, y]")),
                })
                .collect::<Result<Ring, String>>()?;
            closed(ring).map_err(|m| format!("a ring: {m}"))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_with_a_hole() {
        let text = r#"{"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [
            [[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]],
            [[4, 4], [6, 4], [6, 6], [4, 6], [4, 4]]]}}"#;
        let o = parse_geojson(text).unwrap();
        assert!(o.contains(1.0, 1.0) && o.contains(9.0, 5.0));
        assert!(!o.contains(5.0, 5.0) && !o.contains(11.0, 5.0) && !o.contains(-1.0, 5.0));
    }

    #[test]
    fn csv_ring_with_header_and_bad_lines() {
        let o = parse_csv("x,y\n0,0\n4,0\n0,4\n").unwrap();
        assert!(o.contains(1.0, 1.0) && !o.contains(3.0, 3.0));
        assert!(parse_csv("0,0\n1,1\n").unwrap_err().contains("at least 3"));
        assert!(parse_csv("0,0\n1,a\n").unwrap_err().contains("line 2"));
    }

    #[test]
    fn geojson_errors_say_what_was_expected() {
        assert!(
            parse_geojson(r#"{"type": "LineString", "coordinates": [[0,0],[1,1]]}"#)
                .unwrap_err()
                .contains("expected polygons")
        );
        assert!(
            parse_geojson(r#"{"type": "FeatureCollection", "features": []}"#)
                .unwrap_err()
                .contains("no Polygon")
        );
        assert!(parse_geojson("{").unwrap_err().contains("not JSON"));
    }
}
