//! `sweep.csv`: one row per member (its values, status, and every number
//! of its summary's headline or field results and of its comparison), the
//! ranking by the score, and `sweep.png`, each metric against each key.

use plotters::prelude::*;
use std::path::Path;
use talus_solver::files::atomic_write;
use talus_solver::space::Real;

/// One member's row.
#[derive(Clone, Debug)]
pub struct Row {
    pub name: String,
    pub values: Vec<String>,
    /// `completed`, `diverged`, `interrupted`, `failed` or `not run`.
    pub status: String,
    /// (column, value), in the order of the summary.
    pub metrics: Vec<(String, Real)>,
}

impl Row {
    pub fn metric(&self, column: &str) -> Option<Real> {
        self.metrics
            .iter()
            .find(|(c, _)| c == column)
            .map(|m| m.1)
            .filter(|v| v.is_finite())
    }
}

/// How the score ranks: the largest value first, the smallest, or the
/// smallest magnitude.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Goal {
    Max,
    Min,
    Abs,
}

/// A score `COLUMN[:max|:min|:abs]`; without a goal, errors rank by
/// magnitude, rates of success and the critical success index by the
/// largest, anything else by the smallest.
pub fn parse_score(score: &str) -> Result<(String, Goal), String> {
    let (column, goal) = match score.rsplit_once(':') {
        Some((c, "max")) => (c, Some(Goal::Max)),
        Some((c, "min")) => (c, Some(Goal::Min)),
        Some((c, "abs")) => (c, Some(Goal::Abs)),
        Some((_, g)) => return Err(format!("--score {score}: `{g}`: expected max, min or abs")),
        None => (score, None),
    };
    let goal = goal.unwrap_or(if column.contains("error") || column.ends_with("bias_m") {
        Goal::Abs
    } else if [
        "critical_success_index",
        "true_positive_rate",
        "hits_over_observed",
    ]
    .iter()
    .any(|m| column.ends_with(m))
    {
        Goal::Max
    } else {
        Goal::Min
    });
    Ok((column.to_string(), goal))
}

/// The ranks (1 = best) of the rows by `column` toward `goal`; rows
/// without the value (not completed) have none.
pub fn rank(rows: &[Row], column: &str, goal: Goal) -> Vec<Option<usize>> {
    let key = |r: &Row| {
        r.metric(column).map(|v| match goal {
            Goal::Max => -v,
            Goal::Min => v,
            Goal::Abs => v.abs(),
        })
    };
    let mut order: Vec<(usize, Real)> = rows
        .iter()
        .enumerate()
        .filter_map(|(k, r)| key(r).map(|v| (k, v)))
        .collect();
    order.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut ranks = vec![None; rows.len()];
    for (place, (k, _)) in order.into_iter().enumerate() {
        ranks[k] = Some(place + 1);
    }
    ranks
}

/// Writes `sweep.csv`: name, the keys, status, every metric column (the
/// union over the rows, first seen first), score and rank.
pub fn write_csv(
    path: &Path,
    keys: &[String],
    rows: &[Row],
    score: Option<(&str, &[Option<usize>])>,
) -> std::io::Result<()> {
    let mut columns: Vec<String> = Vec::new();
    for r in rows {
        for (c, _) in &r.metrics {
            if !columns.contains(c) {
                columns.push(c.clone());
            }
        }
    }
    let quote = |s: &str| {
        if s.contains([',', '"', '\n']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_string()
        }
    };
    atomic_write(path, |w| {
        let mut head = vec!["name".to_string()];
        head.extend(keys.iter().map(|k| quote(k)));
        head.push("status".into());
        head.extend(columns.iter().cloned());
        if let Some((column, _)) = score {
            head.push(format!("score:{column}"));
            head.push("rank".into());
        }
        writeln!(w, "{}", head.join(","))?;
        for (k, r) in rows.iter().enumerate() {
            let mut line = vec![quote(&r.name)];
            line.extend(r.values.iter().map(|v| quote(v)));
            line.push(r.status.clone());
            for c in &columns {
                line.push(r.metric(c).map(|v| format!("{v}")).unwrap_or_default());
            }
            if let Some((column, ranks)) = score {
                line.push(r.metric(column).map(|v| format!("{v}")).unwrap_or_default());
                line.push(ranks[k].map(|v| v.to_string()).unwrap_or_default());
            }
            writeln!(w, "{}", line.join(","))?;
        }
        Ok(())
    })
}

/// The columns `sweep.png` plots, those the rows have, in this order.
const PLOTTED: [&str; 12] = [
    "runout_m",
    "runout_thick_m",
    "h_over_l",
    "impacted_area_m2",
    "time_to_rest_s",
    "front_m",
    "reference.front_error_percent",
    "reference.surface_rms_m",
    "compare.critical_success_index",
    "compare.true_positive_rate",
    "compare.false_positive_rate",
    "compare.runout_m.error_percent",
];

/// `sweep.png`: a grid of panels, one row per plotted metric (and the
/// score), one column per key; a key's values on x (numbers as they are,
/// other values by their place in the sweep), the metric on y, a point per
/// completed member.
pub fn write_plot(
    path: &Path,
    keys: &[String],
    rows: &[Row],
    score: Option<&str>,
) -> Result<(), String> {
    let mut metrics: Vec<&str> = PLOTTED
        .iter()
        .copied()
        .filter(|c| rows.iter().any(|r| r.metric(c).is_some()))
        .collect();
    if let Some(s) = score
        && !metrics.contains(&s)
        && rows.iter().any(|r| r.metric(s).is_some())
    {
        metrics.push(s);
    }
    if metrics.is_empty() {
        return Ok(());
    }
    let (w, h) = (420 * keys.len() as u32, 260 * metrics.len() as u32);
    crate::output::plot::titled_png(
        path,
        (w.max(420), h + 40),
        "sweep: each metric against each key",
        |root| {
            let panels = root.split_evenly((metrics.len(), keys.len()));
            for (p, area) in panels.iter().enumerate() {
                let (metric, k) = (metrics[p / keys.len()], p % keys.len());
                // Numbers as they are; anything else by its first place in the sweep.
                let mut labels: Vec<&str> = Vec::new();
                let points: Vec<(Real, Real)> = rows
                    .iter()
                    .filter_map(|r| {
                        let y = r.metric(metric)?;
                        let v = r.values[k].as_str();
                        let x = v.parse::<Real>().ok().unwrap_or_else(|| {
                            if !labels.contains(&v) {
                                labels.push(v);
                            }
                            labels.iter().position(|l| *l == v).unwrap_or(0) as Real
                        });
                        Some((x, y))
                    })
                    .collect();
                if points.is_empty() {
                    continue;
                }
                let range = |f: fn(&(Real, Real)) -> Real| {
                    let (lo, hi) = points
                        .iter()
                        .map(f)
                        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), v| {
                            (a.min(v), b.max(v))
                        });
                    let pad = ((hi - lo) * 0.1).max(1e-9 * hi.abs().max(1.0));
                    (lo - pad)..(hi + pad)
                };
                let mut chart = ChartBuilder::on(area)
                    .margin(8)
                    .x_label_area_size(35)
                    .y_label_area_size(60)
                    .build_cartesian_2d(range(|p| p.0), range(|p| p.1))
                    .map_err(|e| e.to_string())?;
                chart
                    .configure_mesh()
                    .x_desc(keys[k].as_str())
                    .y_desc(metric)
                    .label_style(("sans-serif", 12))
                    .axis_desc_style(("sans-serif", 13))
                    .draw()
                    .map_err(|e| e.to_string())?;
                chart
                    .draw_series(points.iter().map(|&p| Circle::new(p, 4, BLUE.filled())))
                    .map_err(|e| e.to_string())?;
            }
            Ok(())
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(name: &str, csi: Option<Real>) -> Row {
        Row {
            name: name.into(),
            values: vec![],
            status: "completed".into(),
            metrics: csi.map(|v| ("c".to_string(), v)).into_iter().collect(),
        }
    }

    #[test]
    fn ranks_follow_the_goal_and_skip_missing_values() {
        let rows = [
            row("a", Some(0.2)),
            row("b", None),
            row("c", Some(-0.5)),
            row("d", Some(0.9)),
        ];
        assert_eq!(
            rank(&rows, "c", Goal::Max),
            vec![Some(2), None, Some(3), Some(1)]
        );
        assert_eq!(
            rank(&rows, "c", Goal::Min),
            vec![Some(2), None, Some(1), Some(3)]
        );
        assert_eq!(
            rank(&rows, "c", Goal::Abs),
            vec![Some(1), None, Some(2), Some(3)]
        );
        assert_eq!(
            parse_score("compare.critical_success_index").unwrap().1,
            Goal::Max
        );
        assert_eq!(
            parse_score("compare.runout_m.error_percent").unwrap().1,
            Goal::Abs
        );
        assert_eq!(parse_score("runout_m:max").unwrap().1, Goal::Max);
        assert!(parse_score("runout_m:best").is_err());
    }
}
