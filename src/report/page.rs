//! `report.html`: one self-contained page per run folder and per sweep
//! folder, written at the end of a run or sweep and by `talus report DIR`.
//! Everything on it is read from the folder's files (summary.json,
//! series.csv, the PNG maps and profiles, animation.gif, compare.json), so
//! a folder of any earlier run can be reported. The images are embedded as
//! data URIs and the style is inline: the file opens from disk in any
//! browser with no network. The page is a minijinja template
//! (`assets/report/`), HTML-escaped by the template engine.

use crate::folder::{flatten, read_case};
use crate::output::animation;
use crate::output::frames::series_column;
use crate::output::plot::{Line, write_lines_png};
use anyhow::Context;
use base64::Engine;
use minijinja::Environment;
use serde::Serialize;
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};
use talus_sim::case::Case;
use talus_solver::space::Real;

/// The page's name in a run or sweep folder.
pub const FILE: &str = "report.html";

/// A result of summary.json on the page: its dotted key, label, unit (in
/// 3D; `unit_2d` in 2D where it differs) and definition.
struct Definition {
    key: &'static str,
    label: &'static str,
    unit: &'static str,
    unit_2d: Option<&'static str>,
    definition: &'static str,
}

const fn def(
    key: &'static str,
    label: &'static str,
    unit: &'static str,
    unit_2d: Option<&'static str>,
    definition: &'static str,
) -> Definition {
    Definition {
        key,
        label,
        unit,
        unit_2d,
        definition,
    }
}

/// The headline results of summary.json, as they appear on the page.
#[rustfmt::skip]
const RESULTS: &[Definition] = &[
    def("headline.front_m", "front", "m", None, "extent of the contiguous material from the wall (free surface in bins of one dx, gaps of at most two bins bridged)"),
    def("headline.thick_front_m", "front of the thick deposit", "m", None, "extent of the deposit at least two particles thick"),
    def("headline.runout_ratio", "runout ratio", "-", None, "(front - initial column length) / initial column length"),
    def("headline.height_at_wall_m", "height at the wall", "m", None, "height of the free surface at the wall at the end"),
    def("headline.final_max_speed_m_s", "final speed", "m/s", None, "largest particle speed at the end"),
    def("headline.entrained_volume_m3", "entrained volume", "m³", Some("m²"), "volume of the erodible layer that moved more than a spacing (with a growth rate: the particles made of it)"),
    def("headline.unmade_volume_m3", "entrained, not yet particles", "m³", Some("m²"), "with a growth rate: eroded and carried by the flow, not yet particles (within half a particle per block either way)"),
    def("headline.reference.reference_front_m", "measured front", "m", None, "front of the measured final surface"),
    def("headline.reference.front_error_percent", "front error", "%", None, "(front - measured front) / measured front"),
    def("headline.reference.thick_front_error_percent", "thick front error", "%", None, "(front of the thick deposit - measured front) / measured front"),
    def("headline.reference.reference_height_at_wall_m", "measured height at the wall", "m", None, "height of the measured final surface at the wall"),
    def("headline.reference.height_at_wall_error_m", "height at the wall error", "m", None, "height at the wall - measured height at the wall"),
    def("headline.reference.surface_rms_m", "surface RMS error", "m", None, "root mean square of the free surface's height minus the measured surface's, over the measured points"),
    def("headline.reference.failure_line_rms_m", "failure line RMS error", "m", None, "the same for the top of the unmoved region against the measured failure line"),
    def("field.runout_m", "runout", "m", None, "horizontal distance from the top of the source to the farthest cell of the final deposit thicker than the threshold"),
    def("field.runout_thick_m", "runout of the thick deposit", "m", None, "the same to the farthest cell of the deposit at least two particles thick"),
    def("field.drop_height_m", "drop height", "m", None, "height of the top of the source above the terrain at that cell"),
    def("field.h_over_l", "H/L", "-", None, "drop height / runout (the Fahrboeschung)"),
    def("field.impacted_area_m2", "impacted area", "m²", Some("m"), "plan area of the cells the flow reached (maximum depth above the threshold)"),
    def("field.deposit_area_m2", "deposit area", "m²", Some("m"), "plan area of the final deposit thicker than the threshold"),
    def("field.released_volume_m3", "released volume", "m³", Some("m²"), "volume of the soil at the start"),
    def("field.deposit_volume_m3", "deposit volume", "m³", Some("m²"), "volume of the soil on the grid at the end"),
    def("field.entrained_volume_m3", "entrained volume", "m³", Some("m²"), "volume the flow took from the erodible layer"),
    def("field.unmade_volume_m3", "entrained, not yet particles", "m³", Some("m²"), "with a growth rate: eroded and carried by the flow, not yet particles (within half a particle per block either way), not in the deposit"),
    def("field.left_terrain_volume_m3", "volume that left the terrain", "m³", Some("m²"), "soil that left the terrain over its edge, removed from the run"),
    def("field.time_to_rest_s", "time to rest", "s", None, "first output time after which the mean speed stayed below the rest speed to the end (empty: not at rest)"),
    def("field.depth_threshold_m", "depth threshold", "m", None, "depth above which a cell counts as reached or covered by the deposit"),
];

/// The facts of the run on the page: dotted key, label, unit.
const FACTS: &[(&str, &str, &str)] = &[
    ("dimension", "dimension", ""),
    ("device", "device", ""),
    ("threads", "threads", ""),
    ("particles.soil", "soil particles", ""),
    ("particles.boundary", "boundary particles", ""),
    ("steps", "steps", ""),
    ("simulated_time_s", "simulated time", "s"),
    ("wall_seconds", "wall time", "s"),
    (
        "particle_steps_per_second",
        "particle-steps per second",
        "1/s",
    ),
    ("smoothing_length_m", "smoothing length h", "m"),
    ("last_dt_s", "last time step", "s"),
];

/// A number as the page shows it: four significant digits, in scientific
/// notation below 1e-3 and from 1e5.
pub fn shown(v: Real) -> String {
    if v == 0.0 || !v.is_finite() {
        format!("{v}")
    } else if v.abs() >= 1e5 || v.abs() < 1e-3 {
        format!("{v:.3e}")
    } else {
        let digits = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.digits$}")
    }
}

/// The value at a dotted key of a JSON document.
fn at<'a>(v: &'a Value, key: &str) -> &'a Value {
    key.split('.').fold(v, |v, k| &v[k])
}

#[derive(Serialize)]
struct Cell {
    key: String,
    label: String,
    /// As summary.json has it (`null` where empty).
    raw: String,
    value: String,
    unit: String,
    definition: String,
}

/// A cell of summary.json's `v`: its exact text and as shown.
fn cell_text(v: &Value) -> (String, String) {
    match v {
        Value::Number(n) if n.is_f64() => (n.to_string(), shown(n.as_f64().unwrap_or(Real::NAN))),
        Value::Number(n) => (n.to_string(), n.to_string()),
        Value::String(s) => (s.clone(), s.clone()),
        Value::Null => ("null".into(), String::new()),
        other => (other.to_string(), other.to_string()),
    }
}

#[derive(Serialize)]
/// A picture of the page, embedded.
pub(crate) struct Figure {
    file: String,
    caption: String,
    /// A data URI.
    src: String,
}

/// The file at `path` as a data URI, None where it is not there. The
/// URI's data is a mark (`EMBED`, the path's bytes in hex, `EMBED`) that
/// `write` streams the file's base64 in place of, so that the page never
/// holds its images in memory (a run's 16 MB animation took the page's
/// writing to 101 MB resident, its copies as bytes, base64 and page).
fn embed(path: &Path) -> anyhow::Result<Option<String>> {
    if !path.is_file() {
        return Ok(None);
    }
    let mime = match path.extension().and_then(|e| e.to_str()) {
        Some("gif") => "image/gif",
        _ => "image/png",
    };
    let data = match path.to_str() {
        Some(name) => {
            let hex: String = name.bytes().map(|b| format!("{b:02x}")).collect();
            format!("{EMBED}{hex}{EMBED}")
        }
        None => {
            let bytes =
                std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
            base64::engine::general_purpose::STANDARD.encode(bytes)
        }
    };
    Ok(Some(format!("data:{mime};base64,{data}")))
}

/// The mark around an embedded file's name in a rendered page (`embed`).
const EMBED: &str = "@@talus-embed@@";

/// Writes the rendered page `html` with each embedded file's base64 in
/// place of its mark (`embed`), the file read as it is written.
fn write_embedding(w: &mut dyn Write, html: &str) -> std::io::Result<()> {
    let mut rest = html;
    while let Some(start) = rest.find(EMBED) {
        let after = &rest[start + EMBED.len()..];
        let Some(end) = after.find(EMBED) else {
            break;
        };
        let name = (0..end)
            .step_by(2)
            .map(|k| u8::from_str_radix(after.get(k..k + 2)?, 16).ok())
            .collect::<Option<Vec<u8>>>()
            .and_then(|bytes| String::from_utf8(bytes).ok());
        let Some(name) = name else {
            break;
        };
        w.write_all(&rest.as_bytes()[..start])?;
        let mut file = std::fs::File::open(&name)
            .map_err(|e| std::io::Error::new(e.kind(), format!("cannot read {name}: {e}")))?;
        let mut encoder =
            base64::write::EncoderWriter::new(&mut *w, &base64::engine::general_purpose::STANDARD);
        std::io::copy(&mut file, &mut encoder)?;
        encoder.finish()?;
        rest = &after[end + EMBED.len()..];
    }
    w.write_all(rest.as_bytes())
}

pub(crate) fn figure(dir: &Path, file: &str, caption: &str) -> anyhow::Result<Option<Figure>> {
    Ok(embed(&dir.join(file))?.map(|src| Figure {
        file: file.into(),
        caption: caption.into(),
        src,
    }))
}

/// The maps and profiles a run writes, in the page's order, with captions.
const FIGURES: &[(&str, &str)] = &[
    (
        "profile.png",
        "the final deposit: particles (moved and unmoved), free surface, unmoved region, measured points",
    ),
    ("profiles.png", "the free surface at output.profile_times"),
    ("deposit_thickness.png", "final deposit thickness (m)"),
    ("max_depth.png", "maximum flow depth (m)"),
    ("max_speed.png", "maximum speed (m/s)"),
    ("max_energy.png", "maximum kinetic energy per unit area"),
    (
        "max_pressure.png",
        "maximum dynamic pressure rho |v|^2 (kPa)",
    ),
    (
        "arrival_time.png",
        "first time the flow depth exceeded the threshold (s)",
    ),
    ("release_thickness.png", "release thickness (m)"),
    (
        "erosion_depth.png",
        "depth taken from the erodible layer (m)",
    ),
];

pub(crate) fn environment() -> Environment<'static> {
    let mut env = Environment::new();
    for (name, text) in [
        ("base.html", include_str!("../../assets/report/base.html")),
        ("run.html", include_str!("../../assets/report/run.html")),
        ("sweep.html", include_str!("../../assets/report/sweep.html")),
    ] {
        env.add_template(name, text)
            .expect("the report templates parse");
    }
    env
}

/// Writes `dir/report.html` for the run folder `dir`.
pub fn write(dir: &Path) -> anyhow::Result<PathBuf> {
    let html = run_page(dir)?;
    write_page(dir, &html)
}

/// Writes the page `html` as `dir/report.html`, its images embedded.
pub(crate) fn write_page(dir: &Path, html: &str) -> anyhow::Result<PathBuf> {
    let path = dir.join(FILE);
    talus_solver::files::atomic_write(&path, |w| write_embedding(w, html))?;
    Ok(path)
}

fn run_page(dir: &Path) -> anyhow::Result<String> {
    let (summary, case) = read_case(dir)?;
    let two_d = case.dimension == 2;
    let facts: Vec<Cell> = FACTS
        .iter()
        .map(|&(key, label, unit)| {
            let (raw, value) = cell_text(at(&summary, key));
            Cell {
                key: key.into(),
                label: label.into(),
                raw,
                value,
                unit: unit.into(),
                definition: String::new(),
            }
        })
        .collect();
    let results: Vec<Cell> = RESULTS
        .iter()
        .filter_map(|d| {
            let v = at(&summary, d.key);
            let present =
                !v.is_null() || (d.key == "field.time_to_rest_s" && summary["field"].is_object());
            present.then(|| {
                let (raw, value) = cell_text(v);
                Cell {
                    key: d.key.into(),
                    label: d.label.into(),
                    raw,
                    value,
                    unit: if two_d {
                        d.unit_2d.unwrap_or(d.unit)
                    } else {
                        d.unit
                    }
                    .into(),
                    definition: d.definition.into(),
                }
            })
        })
        .collect();
    let gauges: Vec<Value> = summary["field"]["gauges"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|g| {
            let cells: Vec<String> = ["x", "y", "arrival_s", "max_depth_m", "max_speed_m_s"]
                .iter()
                .map(|k| cell_text(&g[*k]).1)
                .collect();
            serde_json::json!({ "name": g["name"], "cells": cells })
        })
        .collect();
    let mut figures = Vec::new();
    for (file, caption) in FIGURES {
        figures.extend(figure(dir, file, caption)?);
    }
    for file in files_like(dir, "field_", ".png")? {
        figures.extend(figure(
            dir,
            &file,
            "velocity on the mid-plane (output.field_times)",
        )?);
    }
    let stages: Vec<Value> = summary["stages_applied"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|s| {
            let material =
                toml::to_string(&s["material"]).unwrap_or_else(|_| s["material"].to_string());
            serde_json::json!({ "time": cell_text(&s["time"]).1, "material": material })
        })
        .collect();
    let html = environment()
        .get_template("run.html")?
        .render(minijinja::Value::from(minijinja::value::Serde(
            serde_json::json!({
                "version": env!("CARGO_PKG_VERSION"),
                "name": case.name,
                "status": summary["status"].as_str().unwrap_or("unknown"),
                "diagnosis": summary["diagnosis"].as_str(),
                "facts": facts,
                "results": results,
                "gauges": gauges,
                "animation": embed(&dir.join(animation::FILE))?,
                "frame_interval": case.time.output_interval,
                "figures": figures,
                "series": series_figures(dir, &case)?,
                "comparison": comparison(dir)?,
                "case_toml": case.to_toml().map_err(anyhow::Error::msg)?,
                "stages": stages,
            }),
        )))?;
    Ok(html)
}

/// The files in `dir` named `prefix*suffix`, sorted.
pub(crate) fn files_like(dir: &Path, prefix: &str, suffix: &str) -> anyhow::Result<Vec<String>> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.starts_with(prefix) && n.ends_with(suffix))
        .collect();
    names.sort();
    Ok(names)
}

/// `series_energy.png`, `series_front.png` and `series_speed.png` from
/// series.csv, written into `dir`, and their figures.
fn series_figures(dir: &Path, case: &Case) -> anyhow::Result<Vec<Figure>> {
    let t = series_column(dir, "t")?;
    let column = |name: &str| -> anyhow::Result<Vec<(Real, Real)>> {
        Ok(t.iter()
            .copied()
            .zip(series_column(dir, name)?)
            .filter(|p| p.1.is_finite())
            .collect())
    };
    let energy_unit = if case.dimension == 2 { "J/m" } else { "J" };
    let field = matches!(case.setup(), talus_sim::case::Setup::Field { .. });
    let plots = [
        (
            "series_energy.png",
            format!("kinetic energy ({energy_unit})"),
            vec![("kinetic energy", column("kinetic_energy")?)],
        ),
        (
            "series_front.png",
            if field {
                "travel of the front from the top of the source (m)".to_string()
            } else {
                "front from the wall (m)".to_string()
            },
            vec![("front", column("front")?)],
        ),
        (
            "series_speed.png",
            "speed (m/s)".to_string(),
            vec![
                ("largest speed", column("max_speed")?),
                ("mean speed", column("mean_speed")?),
            ],
        ),
    ];
    let mut figures = Vec::new();
    for (file, what, data) in plots {
        let lines: Vec<Line> = data
            .iter()
            .map(|(label, points)| Line {
                label: label.to_string(),
                points,
                measured: false,
            })
            .collect();
        let path = dir.join(file);
        write_lines_png(
            &path,
            &format!("{}: {what}", case.name),
            ("t (s)", &what),
            &lines,
        )
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        figures.extend(figure(dir, file, &what)?);
    }
    Ok(figures)
}

/// What `talus compare` wrote into `dir`, if it ran.
fn comparison(dir: &Path) -> anyhow::Result<Option<Value>> {
    let path = dir.join("compare.json");
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let c: Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))?;
    let mut numbers = Vec::new();
    flatten("", &c, &mut numbers);
    let scores: Vec<Value> = numbers
        .into_iter()
        .map(|(key, v)| serde_json::json!({ "key": key, "raw": v.to_string(), "value": shown(v) }))
        .collect();
    Ok(Some(serde_json::json!({
        "what": format!(
            "{} against {} ({}; compared: {}, {})",
            c["run"].as_str().unwrap_or(""),
            c["observed"].as_str().unwrap_or(""),
            c["kind"].as_str().unwrap_or(""),
            c["simulated"].as_str().unwrap_or(""),
            c["resampling"].as_str().unwrap_or(""),
        ),
        "scores": scores,
        "figure": embed(&dir.join("compare.png"))?,
    })))
}

/// The cells of a CSV line (quotes as `sweep.csv` writes them).
pub(crate) fn split_csv(line: &str) -> Vec<String> {
    let (mut cells, mut cell, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => cells.push(std::mem::take(&mut cell)),
            c => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_show_four_significant_digits() {
        for (v, s) in [
            (0.44, "0.4400"),
            (955.34, "955.3"),
            (12345.6, "12346"),
            (-6.8612, "-6.861"),
            (1.2e-4, "1.200e-4"),
            (3.6e7, "3.600e7"),
            (0.0, "0"),
        ] {
            assert_eq!(shown(v), s, "{v}");
        }
    }

    #[test]
    fn csv_cells_keep_quoted_commas() {
        assert_eq!(
            split_csv(r#"a,"b,c","say ""hi""",,1"#),
            vec!["a", "b,c", r#"say "hi""#, "", "1"]
        );
    }
}
