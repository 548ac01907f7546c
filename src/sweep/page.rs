//! The page of a sweep folder (`report.html`): the members ranked by
//! their score, each linked to its own run page, with the sweep's plot and
//! ensemble maps (`report::page` draws the run pages and holds the page's
//! templates).

use super::Sweep;
use crate::report::page::{FILE, environment, figure, files_like, shown, split_csv, write_page};
use anyhow::Context;
use serde_json::Value;
use std::path::{Path, PathBuf};
use talus_solver::space::Real;

/// Writes `dir/report.html` for the sweep folder `dir`.
pub fn write(dir: &Path) -> anyhow::Result<PathBuf> {
    let html = sweep_page(dir)?;
    write_page(dir, &html)
}

/// Writes `dir/report.html` for `dir`, a sweep folder (one with
/// sweep.json) or a run folder.
pub fn write_folder(dir: &Path) -> anyhow::Result<PathBuf> {
    if dir.join("sweep.json").is_file() {
        write(dir)
    } else {
        crate::report::page::write(dir)
    }
}

fn sweep_page(dir: &Path) -> anyhow::Result<String> {
    let plan = Sweep::read(dir)?;
    let csv = dir.join("sweep.csv");
    let text = std::fs::read_to_string(&csv)
        .with_context(|| format!("{}: cannot read (collect the sweep first)", csv.display()))?;
    let mut lines = text.lines().map(split_csv);
    let header = lines.next().unwrap_or_default();
    let rank = header.iter().position(|h| h == "rank");
    let mut rows: Vec<Vec<String>> = lines.collect();
    // Ranked members first, by rank; the others after, in the plan's order.
    rows.sort_by_key(|r| {
        rank.and_then(|k| r.get(k)?.parse::<usize>().ok())
            .unwrap_or(usize::MAX)
    });
    let members: Vec<Value> = rows
        .into_iter()
        .map(|cells| {
            let report = format!("{}/{FILE}", cells[0]);
            let cells: Vec<String> = cells
                .iter()
                .map(|c| c.parse::<Real>().map(shown).unwrap_or_else(|_| c.clone()))
                .collect();
            serde_json::json!({
                "cells": cells,
                "report": dir.join(&report).is_file().then_some(report),
            })
        })
        .collect();
    let mut figures = Vec::new();
    figures.extend(figure(
        dir,
        "sweep.png",
        "each metric against each varied key",
    )?);
    let ensemble = dir.join("ensemble");
    if ensemble.is_dir() {
        let mut names = files_like(&ensemble, "impact_probability", ".png")?;
        names.extend(
            files_like(&ensemble, "", ".png")?
                .into_iter()
                .filter(|n| !n.starts_with("impact_probability")),
        );
        for n in names {
            figures.extend(figure(
                dir,
                &format!("ensemble/{n}"),
                "ensemble map over the members",
            )?);
        }
    }
    let score = header
        .iter()
        .find_map(|h| h.strip_prefix("score:"))
        .map(str::to_string);
    let html = environment()
        .get_template("sweep.html")?
        .render(minijinja::Value::from(minijinja::value::Serde(
            serde_json::json!({
                "version": env!("CARGO_PKG_VERSION"),
                "name": plan.case.file_stem().map(|s| s.to_string_lossy().into_owned()),
                "keys": plan.keys,
                "score": score,
                "header": header,
                "members": members,
                "figures": figures,
            }),
        )))?;
    Ok(html)
}
