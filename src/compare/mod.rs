//! A run against an observed event (`talus compare`): the confusion of the
//! simulated and observed areas cell by cell, the runout, H/L and front
//! along the flow of each, areas, volumes and thickness errors, written as
//! `compare.json` and `compare.png` (docs/field.md, "Back-analysis").
//!
//! What is compared: an observed deposit with the final deposit; a DEM of
//! difference with the simulated change of the surface, final deposit minus
//! release thickness minus the depth taken from an erodible layer
//! (deposition positive, the source's depletion and the eroded bed
//! negative), its lowered area (change below minus the threshold) scored
//! as the raised one is, with the volumes lost (`lowering`);
//! an impact mask or outline with the impact area (cells whose maximum flow
//! depth exceeded the threshold). A cell is in an area when its depth
//! exceeds the run's `output.depth_threshold` (or `--threshold`).
//!
//! With S the simulated area and O the observed one, over the covered cells:
//! hits `TP = |S and O|`, false alarms `FP = |S and not O|`, misses
//! `FN = |O and not S|`, correct negatives `TN` the rest; the true positive
//! rate `TP/(TP+FN)` and false positive rate `FP/(FP+TN)` of the ROC
//! (r.avaflow, Mergili et al. 2017, evaluates runs on this plane), and the
//! critical success index `TP/(TP+FP+FN)` (the Jaccard index of the two
//! areas); AIMEC's area ratios (Fischer 2013, AvaFrame ana3AIMEC): hits,
//! misses and false alarms over the observed area.

pub mod observed;

use crate::folder::FieldRun;
use crate::output::plot::{self, Outcome};
use observed::{Observed, ObservedKind};
use serde::Serialize;
use std::path::Path;
use talus_solver::space::Real;

/// A simulated and an observed value and the simulated one's error.
#[derive(Clone, Debug, Serialize)]
pub struct Versus {
    pub simulated: Real,
    pub observed: Real,
    /// simulated - observed.
    pub error: Real,
    /// 100 (simulated - observed) / observed.
    pub error_percent: Real,
}

impl Versus {
    fn new(simulated: Real, observed: Real) -> Versus {
        Versus {
            simulated,
            observed,
            error: simulated - observed,
            error_percent: 100.0 * (simulated - observed) / observed,
        }
    }
}

/// The front of each area along the main flow direction.
#[derive(Clone, Debug, Serialize)]
pub struct FrontAlongFlow {
    /// The unit plan direction from the top of the source to the observed
    /// area's centroid.
    pub direction: [Real; 2],
    /// The farthest cell of each area along it from the top of the source, m.
    pub front_m: Versus,
}

/// The thickness of the cells both areas cover.
#[derive(Clone, Debug, Serialize)]
pub struct ThicknessError {
    pub cells: usize,
    /// sqrt(mean (simulated - observed)^2), m.
    pub rms_m: Real,
    /// mean (simulated - observed), m.
    pub bias_m: Real,
}

/// A DEM of difference's lowered cells (change below minus the
/// threshold: the source's scar and the eroded bed) against the run's.
#[derive(Clone, Debug, Serialize)]
pub struct Lowering {
    pub hits: usize,
    pub misses: usize,
    pub false_alarms: usize,
    /// TP / (TP + FP + FN) of the lowered areas.
    pub critical_success_index: Real,
    /// Plan area of each lowered area, m^2.
    pub area_m2: Versus,
    /// The volume lost, the sum of the negative change, over the covered cells, m^3.
    pub volume_m3: Versus,
}

/// `compare.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    pub run: String,
    pub observed: String,
    pub kind: ObservedKind,
    /// What of the run is compared: `deposit`, `deposit - release` or `impact`.
    pub simulated: &'static str,
    pub resampling: &'static str,
    pub depth_threshold_m: Real,
    pub cell_size_m: Real,
    /// Cells of the run's grid the observation covers (the only ones counted).
    pub covered_cells: usize,
    pub hits: usize,
    pub misses: usize,
    pub false_alarms: usize,
    pub correct_negatives: usize,
    pub true_positive_rate: Real,
    pub false_positive_rate: Real,
    /// TP / (TP + FP + FN), the Jaccard index.
    pub critical_success_index: Real,
    /// AIMEC: hits, misses and false alarms over the observed area.
    pub hits_over_observed: Real,
    pub misses_over_observed: Real,
    pub false_alarms_over_observed: Real,
    /// Plan area of each area, m^2.
    pub area_m2: Versus,
    /// Horizontal distance from the top of the source to the farthest cell of each area, m.
    pub runout_m: Versus,
    /// Drop from the top of the source to the terrain at that cell over the runout.
    pub h_over_l: Versus,
    pub front_along_flow: FrontAlongFlow,
    /// The run's impact area (maximum depth over the threshold) and final
    /// deposit area, whatever is compared, m^2.
    pub impacted_area_m2: Real,
    pub deposit_area_m2: Real,
    /// Depth kinds: volume of each (for a DoD the deposited part, the positive change), m^3.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub volume_m3: Option<Versus>,
    /// Depth kinds: thickness (or change) where both areas are.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thickness: Option<ThicknessError>,
    /// DEM of difference: the lowered area and the volume lost.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lowering: Option<Lowering>,
}

/// The run's side of the comparison: its area and (for depth kinds) depths.
struct Simulated {
    what: &'static str,
    depth: Vec<Real>,
}

fn simulated(run: &FieldRun, kind: ObservedKind) -> Simulated {
    match kind {
        ObservedKind::Deposit => Simulated {
            what: "deposit",
            depth: run.deposit.clone(),
        },
        ObservedKind::Dod => Simulated {
            what: match run.erosion {
                Some(_) => "deposit - release - erosion",
                None => "deposit - release",
            },
            depth: (0..run.deposit.len())
                .map(|k| {
                    let eroded = run.erosion.as_ref().map_or(0.0, |e| e[k]);
                    run.deposit[k] - run.release[k] - eroded
                })
                .collect(),
        },
        ObservedKind::Mask | ObservedKind::Outline => Simulated {
            what: "impact",
            depth: run.max_depth.clone(),
        },
    }
}

/// Compares `run` with `observed`; `threshold` replaces the run's depth threshold.
pub fn compare(
    run: &FieldRun,
    observed: &Observed,
    threshold: Option<Real>,
) -> (Comparison, Vec<Outcome>) {
    let threshold = threshold.unwrap_or(run.threshold);
    let sim = simulated(run, observed.kind);
    let s_area: Vec<bool> = sim.depth.iter().map(|&d| d > threshold).collect();
    let o_area = observed.area(threshold);
    let n = s_area.len();
    let outcome: Vec<Outcome> = (0..n)
        .map(|k| match (observed.covered[k], s_area[k], o_area[k]) {
            (false, _, _) => Outcome::NotCovered,
            (true, true, true) => Outcome::Hit,
            (true, false, true) => Outcome::Miss,
            (true, true, false) => Outcome::FalseAlarm,
            (true, false, false) => Outcome::None,
        })
        .collect();
    let count = |o: Outcome| outcome.iter().filter(|&&x| x == o).count();
    let (tp, fn_, fp, tn) = (
        count(Outcome::Hit),
        count(Outcome::Miss),
        count(Outcome::FalseAlarm),
        count(Outcome::None),
    );
    let ratio = |a: usize, b: usize| a as Real / b as Real;
    let cell_area = run.cell_area();
    let s_in = |k: usize| observed.covered[k] && s_area[k];
    let o_in = |k: usize| observed.covered[k] && o_area[k];
    let g = &run.ground;
    let centre = |k: usize| g.centre(k / g.ncols, k % g.ncols);
    let [sx, sy, sz] = run.source_top;
    // Runout and drop to the farthest cell of an area.
    let reach = |inside: &dyn Fn(usize) -> bool| -> (Real, Real) {
        let far = (0..n)
            .filter(|&k| inside(k))
            .map(|k| {
                let (x, y) = centre(k);
                ((x - sx).hypot(y - sy), k)
            })
            .max_by(|a, b| a.0.total_cmp(&b.0));
        match far {
            Some((d, k)) => (d, (sz - g.values[k]) / d),
            None => (0.0, Real::NAN),
        }
    };
    let (s_runout, s_hl) = reach(&s_in);
    let (o_runout, o_hl) = reach(&o_in);
    let direction = flow_direction(
        &(0..n).filter(|&k| o_in(k)).map(centre).collect::<Vec<_>>(),
        (sx, sy),
    );
    let along = |inside: &dyn Fn(usize) -> bool| {
        (0..n)
            .filter(|&k| inside(k))
            .map(|k| {
                let (x, y) = centre(k);
                (x - sx) * direction[0] + (y - sy) * direction[1]
            })
            .fold(0.0, Real::max)
    };
    let (volume_m3, thickness) = match &observed.depth {
        Some(o_depth) => {
            let deposited = |d: &[Real]| {
                (0..n)
                    .filter(|&k| observed.covered[k])
                    .map(|k| d[k].max(0.0))
                    .sum::<Real>()
                    * cell_area
            };
            let both: Vec<usize> = (0..n).filter(|&k| s_in(k) && o_in(k)).collect();
            let diffs: Vec<Real> = both.iter().map(|&k| sim.depth[k] - o_depth[k]).collect();
            let m = diffs.len().max(1) as Real;
            (
                Some(Versus::new(deposited(&sim.depth), deposited(o_depth))),
                Some(ThicknessError {
                    cells: diffs.len(),
                    rms_m: (diffs.iter().map(|d| d * d).sum::<Real>() / m).sqrt(),
                    bias_m: diffs.iter().sum::<Real>() / m,
                }),
            )
        }
        None => (None, None),
    };
    let lowering = observed
        .depth
        .as_deref()
        .filter(|_| observed.kind == ObservedKind::Dod)
        .map(|o_depth| lowering(&sim.depth, o_depth, &observed.covered, threshold, cell_area));
    let observed_cells = tp + fn_;
    let comparison = Comparison {
        run: run.dir.display().to_string(),
        observed: observed.path.display().to_string(),
        kind: observed.kind,
        simulated: sim.what,
        resampling: observed.resampling,
        depth_threshold_m: threshold,
        cell_size_m: g.cell,
        covered_cells: observed.covered.iter().filter(|&&c| c).count(),
        hits: tp,
        misses: fn_,
        false_alarms: fp,
        correct_negatives: tn,
        true_positive_rate: ratio(tp, tp + fn_),
        false_positive_rate: ratio(fp, fp + tn),
        critical_success_index: ratio(tp, tp + fp + fn_),
        hits_over_observed: ratio(tp, observed_cells),
        misses_over_observed: ratio(fn_, observed_cells),
        false_alarms_over_observed: ratio(fp, observed_cells),
        area_m2: Versus::new(
            (tp + fp) as Real * cell_area,
            observed_cells as Real * cell_area,
        ),
        runout_m: Versus::new(s_runout, o_runout),
        h_over_l: Versus::new(s_hl, o_hl),
        front_along_flow: FrontAlongFlow {
            direction,
            front_m: Versus::new(along(&s_in), along(&o_in)),
        },
        impacted_area_m2: run.max_depth.iter().filter(|&&d| d > threshold).count() as Real
            * cell_area,
        deposit_area_m2: run.deposit.iter().filter(|&&d| d > threshold).count() as Real * cell_area,
        volume_m3,
        thickness,
        lowering,
    };
    (comparison, outcome)
}

/// The lowered cells (change below `-threshold`) of the simulated and the
/// observed change over the covered cells, and the volume each lost.
fn lowering(
    simulated: &[Real],
    observed: &[Real],
    covered: &[bool],
    threshold: Real,
    cell_area: Real,
) -> Lowering {
    let cells = || (0..simulated.len()).filter(|&k| covered[k]);
    let (s, o) = (
        |k: usize| simulated[k] < -threshold,
        |k: usize| observed[k] < -threshold,
    );
    let count = |f: &dyn Fn(usize) -> bool| cells().filter(|&k| f(k)).count();
    let (tp, fp, fn_) = (
        count(&|k| s(k) && o(k)),
        count(&|k| s(k) && !o(k)),
        count(&|k| !s(k) && o(k)),
    );
    let lost = |d: &[Real]| cells().map(|k| (-d[k]).max(0.0)).sum::<Real>() * cell_area;
    Lowering {
        hits: tp,
        misses: fn_,
        false_alarms: fp,
        critical_success_index: tp as Real / (tp + fp + fn_) as Real,
        area_m2: Versus::new(
            (tp + fp) as Real * cell_area,
            (tp + fn_) as Real * cell_area,
        ),
        volume_m3: Versus::new(lost(simulated), lost(observed)),
    }
}

/// The unit direction from `source` to the centroid of `cells` (along x if
/// they are empty or centred on it).
fn flow_direction(cells: &[(Real, Real)], (sx, sy): (Real, Real)) -> [Real; 2] {
    let m = cells.len().max(1) as Real;
    let (cx, cy) = cells
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / m, b + y / m));
    let (dx, dy) = (cx - sx, cy - sy);
    let len = dx.hypot(dy);
    if cells.is_empty() || len == 0.0 {
        [1.0, 0.0]
    } else {
        [dx / len, dy / len]
    }
}

/// Reads the run and the observation, compares them, and writes
/// `compare.json` and `compare.png` into `out` (the run folder by default).
pub fn compare_folder(
    dir: &Path,
    observed: &Path,
    kind: Option<ObservedKind>,
    threshold: Option<Real>,
    dem: Option<&Path>,
    out: &Path,
) -> anyhow::Result<Comparison> {
    let run = FieldRun::read(dir, dem)?;
    let kind = kind.unwrap_or_else(|| ObservedKind::of_path(observed));
    let obs = Observed::read(observed, kind, &run.ground)?;
    let (c, outcome) = compare(&run, &obs, threshold);
    std::fs::create_dir_all(out).map_err(|e| anyhow::anyhow!("{}: {e}", out.display()))?;
    let json = out.join("compare.json");
    let text = serde_json::to_string_pretty(&c).expect("comparison serialises");
    talus_solver::files::atomic_write(&json, |w| w.write_all(text.as_bytes()))?;
    let depth: Vec<Real> = simulated(&run, kind)
        .depth
        .iter()
        .map(|&d| {
            if d > c.depth_threshold_m {
                d
            } else {
                Real::NAN
            }
        })
        .collect();
    let png = out.join("compare.png");
    plot::write_comparison_png(
        &png,
        &format!("{} against {}", dir.display(), observed.display()),
        &run.ground,
        &depth,
        &obs.area(c.depth_threshold_m),
        &outcome,
    )
    .map_err(|e| anyhow::anyhow!("{}: {e}", png.display()))?;
    Ok(c)
}

impl std::fmt::Display for Comparison {
    /// The table `talus compare` prints.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{} ({}) against the run's {}, threshold {} m, {} covered cells of {} m",
            self.observed,
            self.kind,
            self.simulated,
            self.depth_threshold_m,
            self.covered_cells,
            self.cell_size_m
        )?;
        writeln!(
            f,
            "{:<34} {:>14} {:>14} {:>14}",
            "", "simulated", "observed", "error"
        )?;
        let row = |f: &mut std::fmt::Formatter<'_>, name: &str, v: &Versus, unit: &str| {
            writeln!(
                f,
                "{:<34} {:>14.4} {:>14.4} {:>+13.2}%",
                format!("{name} ({unit})"),
                v.simulated,
                v.observed,
                v.error_percent
            )
        };
        row(f, "runout", &self.runout_m, "m")?;
        row(
            f,
            "front along the flow",
            &self.front_along_flow.front_m,
            "m",
        )?;
        row(f, "H/L", &self.h_over_l, "-")?;
        row(f, "area", &self.area_m2, "m2")?;
        if let Some(v) = &self.volume_m3 {
            row(f, "volume", v, "m3")?;
        }
        writeln!(
            f,
            "hits {}, misses {}, false alarms {}, correct negatives {}",
            self.hits, self.misses, self.false_alarms, self.correct_negatives
        )?;
        write!(
            f,
            "true positive rate {:.4}, false positive rate {:.4}, critical success index {:.4}",
            self.true_positive_rate, self.false_positive_rate, self.critical_success_index
        )?;
        if let Some(t) = &self.thickness {
            write!(
                f,
                "\nthickness over {} cells in both: RMS {:.3} m, bias {:+.3} m",
                t.cells, t.rms_m, t.bias_m
            )?;
        }
        if let Some(l) = &self.lowering {
            writeln!(
                f,
                "\nlowered (scar and erosion): hits {}, misses {}, false alarms {}, critical success index {:.4}",
                l.hits, l.misses, l.false_alarms, l.critical_success_index
            )?;
            row(f, "lowered area", &l.area_m2, "m2")?;
            write!(
                f,
                "{:<34} {:>14.4} {:>14.4} {:>+13.2}%",
                "volume lost (m3)",
                l.volume_m3.simulated,
                l.volume_m3.observed,
                l.volume_m3.error_percent
            )?;
        }
        Ok(())
    }
}
