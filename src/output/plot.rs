//! PNG plots (plotters, bitmap backend, with an embedded DejaVu Sans so that
//! they draw on machines without system fonts): the final deposit (particles,
//! the simulated free surface and unmoved region, the measured points),
//! profiles of several times or runs, and maps of the velocity field.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;
use talus_sim::terrain::raster::Raster;
use talus_solver::measure::{Profile, VelocityField};
use talus_solver::space::Real;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// What goes on the profile plot.
pub struct ProfilePlot<'a> {
    pub title: &'a str,
    /// (x, z) of soil particles and whether each moved.
    pub particles: &'a [(Real, Real, bool)],
    pub surface: &'a Profile,
    pub failure: Option<&'a Profile>,
    pub measured_surface: Option<&'a [(Real, Real)]>,
    pub measured_failure: Option<&'a [(Real, Real)]>,
}

fn line(p: &Profile) -> Vec<(f64, f64)> {
    p.heights
        .iter()
        .enumerate()
        .map(|(k, h)| ((k as f64 + 0.5) * p.dx, *h))
        .collect()
}

/// The chart every x-z plot draws on.
type XzChart<'a> = ChartContext<'a, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws an x-z plot of `size` pixels over `[0, x_max] x [0, z_max]` with
/// `draw`, adds the legend, and writes it to `path` atomically.
fn xz_plot(
    path: &Path,
    title: &str,
    axes: (&str, &str),
    size: (u32, u32),
    (x_max, z_max): (Real, Real),
    draw: impl FnOnce(&mut XzChart) -> Result<(), String>,
) -> Result<(), String> {
    register_font();
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 26))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x_max, 0.0..z_max)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(axes.0)
            .y_desc(axes.1)
            .label_style(("sans-serif", 18))
            .draw()
            .map_err(|e| e.to_string())?;
        draw(&mut chart)?;
        legend(&mut chart, 18)?;
        root.present().map_err(|e| e.to_string())?;
    }
    std::fs::rename(&tmp, path).map_err(|e| e.to_string())
}

/// Axes named `names` with labels of `size` points and no grid lines.
pub(crate) fn plain_axes(
    chart: &mut XzChart,
    names: (&str, &str),
    size: u32,
) -> Result<(), String> {
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(names.0)
        .y_desc(names.1)
        .label_style(("sans-serif", size))
        .draw()
        .map_err(|e| e.to_string())
}

/// The legend of the labelled series, in `size` point type.
pub(crate) fn legend(chart: &mut XzChart, size: u32) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", size))
        .draw()
        .map_err(|e| e.to_string())
}

/// A line through `points` with its legend entry.
fn draw_line(
    chart: &mut XzChart,
    points: Vec<(Real, Real)>,
    colour: RGBAColor,
    label: &str,
) -> Result<(), String> {
    chart
        .draw_series(LineSeries::new(points, colour.stroke_width(2)))
        .map_err(|e| e.to_string())?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    Ok(())
}

/// Crosses at `points` with their legend entry.
pub(crate) fn draw_crosses(
    chart: &mut XzChart,
    points: &[(Real, Real)],
    colour: RGBAColor,
    label: &str,
) -> Result<(), String> {
    chart
        .draw_series(
            points
                .iter()
                .map(|&p| Cross::new(p, 6, colour.stroke_width(2))),
        )
        .map_err(|e| e.to_string())?
        .label(label)
        .legend(move |(x, y)| Cross::new((x + 10, y), 6, colour.stroke_width(2)));
    Ok(())
}

pub fn write_profile_png(path: &Path, plot: &ProfilePlot) -> Result<(), String> {
    let x_max = plot
        .particles
        .iter()
        .map(|p| p.0)
        .chain(plot.measured_surface.unwrap_or(&[]).iter().map(|p| p.0))
        .fold(0.0, Real::max)
        * 1.05;
    let z_max = plot.particles.iter().map(|p| p.1).fold(0.0, Real::max) * 1.3;
    let width = 1600u32;
    let height = ((width as Real * z_max / x_max).clamp(300.0, 1200.0) as u32).max(420);
    let axes = ("x (m)", "z (m)");
    xz_plot(
        path,
        plot.title,
        axes,
        (width, height),
        (x_max, z_max),
        |chart| {
            let moved = RGBColor(240, 170, 90);
            let still = RGBColor(120, 150, 200);
            chart
                .draw_series(plot.particles.iter().map(|&(x, z, m)| {
                    Circle::new((x, z), 1, if m { moved.filled() } else { still.filled() })
                }))
                .map_err(|e| e.to_string())?;
            draw_line(
                chart,
                line(plot.surface),
                BLACK.to_rgba(),
                "talus free surface",
            )?;
            if let Some(f) = plot.failure {
                draw_line(chart, line(f), BLUE.to_rgba(), "talus unmoved region")?;
            }
            if let Some(m) = plot.measured_surface {
                draw_crosses(chart, m, RED.to_rgba(), "experiment: surface")?;
            }
            if let Some(m) = plot.measured_failure {
                chart
                    .draw_series(
                        m.iter()
                            .map(|&p| TriangleMarker::new(p, 6, MAGENTA.filled())),
                    )
                    .map_err(|e| e.to_string())?
                    .label("experiment: failure line")
                    .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, MAGENTA.filled()));
            }
            Ok(())
        },
    )
}

/// One line of a profile plot.
pub struct Line<'a> {
    pub label: String,
    pub points: &'a [(Real, Real)],
    /// Measured data draw as crosses, simulated data as lines.
    pub measured: bool,
}

/// A profile plot of several lines (profiles over time, or of several runs).
pub fn write_lines_png(
    path: &Path,
    title: &str,
    axes: (&str, &str),
    lines: &[Line],
) -> Result<(), String> {
    let all = || lines.iter().flat_map(|l| l.points.iter());
    let x_max = all().map(|p| p.0).fold(1e-9, Real::max) * 1.05;
    let z_max = all().map(|p| p.1).fold(1e-9, Real::max) * 1.25;
    xz_plot(path, title, axes, (1600, 700), (x_max, z_max), |chart| {
        for (k, l) in lines.iter().enumerate() {
            if l.measured {
                draw_crosses(chart, l.points, BLACK.to_rgba(), &l.label)?;
            } else {
                draw_line(
                    chart,
                    l.points.to_vec(),
                    Palette99::pick(k).to_rgba(),
                    &l.label,
                )?;
            }
        }
        Ok(())
    })
}

/// A plot of simulated profiles (label, points) and measured points.
pub fn write_profiles_png(
    path: &Path,
    title: &str,
    simulated: &[(String, Vec<(Real, Real)>)],
    measured: Option<&[(Real, Real)]>,
) -> Result<(), String> {
    let mut lines: Vec<Line> = simulated
        .iter()
        .map(|(label, points)| Line {
            label: label.clone(),
            points,
            measured: false,
        })
        .collect();
    if let Some(points) = measured {
        lines.push(Line {
            label: "experiment: final surface".into(),
            points,
            measured: true,
        });
    }
    write_lines_png(path, title, ("x (m)", "height (m)"), &lines)
}

/// A profile's (bin centre, height) points, empty bins left out.
pub fn profile_points(p: &Profile) -> Vec<(Real, Real)> {
    line(p).into_iter().filter(|q| q.1 > 0.0).collect()
}

/// Diverging colour map: blue (-1) through white (0) to red (+1).
fn diverging(s: Real) -> RGBColor {
    let s = s.clamp(-1.0, 1.0);
    let fade = |c: u8, t: Real| (255.0 + (c as Real - 255.0) * t) as u8;
    if s >= 0.0 {
        RGBColor(fade(180, s), fade(20, s), fade(30, s))
    } else {
        RGBColor(fade(30, -s), fade(60, -s), fade(180, -s))
    }
}

/// Maps of vx and vz (side by side, each with its colour scale, symmetric
/// about zero; grey where there is no material).
pub fn write_field_png(path: &Path, title: &str, field: &VelocityField) -> Result<(), String> {
    register_font();
    let dx = field.dx;
    let x_range = (field.origin.0 - 0.5 * dx)..(field.origin.0 + (field.nx as Real - 0.5) * dx);
    let z_range = (field.origin.1 - 0.5 * dx)..(field.origin.1 + (field.nz as Real - 0.5) * dx);
    let aspect = (z_range.end - z_range.start) / (x_range.end - x_range.start);
    let panel_w = 800u32;
    let height = ((panel_w as Real * aspect) as u32 + 140).clamp(320, 1400);
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (2 * panel_w, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 26))
            .map_err(|e| e.to_string())?;
        let panels = root.split_evenly((1, 2));
        for (c, area) in panels.iter().enumerate() {
            let name = ["vx", "vz"][c];
            let pick = |v: &(Real, Real)| if c == 0 { v.0 } else { v.1 };
            let vmax = field
                .v
                .iter()
                .flatten()
                .map(|v| pick(v).abs())
                .fold(1e-12, Real::max);
            let (map, bar) = area.split_horizontally(panel_w - 110);
            let mut chart = ChartBuilder::on(&map)
                .caption(format!("{name} (m/s)"), ("sans-serif", 22))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(x_range.clone(), z_range.clone())
                .map_err(|e| e.to_string())?;
            // Grey where there is no material, so that white means zero.
            chart
                .plotting_area()
                .fill(&RGBColor(215, 215, 215))
                .map_err(|e| e.to_string())?;
            plain_axes(&mut chart, ("x (m)", "z (m)"), 16)?;
            chart
                .draw_series(field.v.iter().enumerate().filter_map(|(k, v)| {
                    let v = v.as_ref()?;
                    let (x, z) = field.point(k);
                    let colour = diverging(pick(v) / vmax);
                    Some(Rectangle::new(
                        [(x - 0.5 * dx, z - 0.5 * dx), (x + 0.5 * dx, z + 0.5 * dx)],
                        colour.filled(),
                    ))
                }))
                .map_err(|e| e.to_string())?;
            colour_bar(&bar, None, (-vmax, vmax), |v| diverging(v / vmax))?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    std::fs::rename(&tmp, path).map_err(|e| e.to_string())
}

/// A vertical colour scale over `[lo, hi]` filling `area`, its labels on
/// the right, `caption` above it.
pub(crate) fn colour_bar(
    area: &Area,
    caption: Option<&str>,
    (lo, hi): (Real, Real),
    colour: impl Fn(Real) -> RGBColor,
) -> Result<(), String> {
    let mut builder = ChartBuilder::on(area);
    if let Some(c) = caption {
        builder.caption(c, ("sans-serif", 18));
    }
    let mut scale = builder
        .margin_top(30)
        .margin_bottom(55)
        .margin_left(10)
        .margin_right(10)
        .right_y_label_area_size(80)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| e.to_string())?;
    scale
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 100;
    scale
        .draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as Real / steps as Real;
            let b = a + (hi - lo) / steps as Real;
            Rectangle::new([(0.0, a), (1.0, b)], colour(0.5 * (a + b)).filled())
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// A sequential colour map (dark blue through green to yellow, after
/// viridis), `s` in [0, 1].
pub(crate) fn sequential(s: Real) -> RGBColor {
    const STOPS: [(u8, u8, u8); 5] = [
        (68, 1, 84),
        (59, 82, 139),
        (33, 145, 140),
        (94, 201, 98),
        (253, 231, 37),
    ];
    let t = s.clamp(0.0, 1.0) * (STOPS.len() - 1) as Real;
    let k = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - k as Real;
    let mix = |a: u8, b: u8| (a as Real + (b as Real - a as Real) * f).round() as u8;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Hillshade of a height raster in [0, 1]: Lambertian shading under a sun
/// from the north-west (azimuth 315 degrees) 45 degrees high, the slope from
/// central differences (one-sided at edges and no data).
pub fn hillshade(ground: &Raster) -> Vec<Real> {
    let (nr, nc, cell) = (ground.nrows, ground.ncols, ground.cell);
    let z = |r: isize, c: isize| -> Option<Real> {
        if r < 0 || c < 0 || r >= nr as isize || c >= nc as isize {
            return None;
        }
        let v = ground.get(r as usize, c as usize);
        v.is_finite().then_some(v)
    };
    let diff = |a: Option<Real>, mid: Real, b: Option<Real>| match (a, b) {
        (Some(a), Some(b)) => (b - a) / (2.0 * cell),
        (None, Some(b)) => (b - mid) / cell,
        (Some(a), None) => (mid - a) / cell,
        (None, None) => 0.0,
    };
    let (az, alt) = ((315.0 as Real).to_radians(), (45.0 as Real).to_radians());
    let sun = [az.sin() * alt.cos(), az.cos() * alt.cos(), alt.sin()];
    let mut shade = vec![Real::NAN; nr * nc];
    for r in 0..nr as isize {
        for c in 0..nc as isize {
            let Some(mid) = z(r, c) else { continue };
            let gx = diff(z(r, c - 1), mid, z(r, c + 1));
            // Rows run from the north: north is row - 1.
            let gy = diff(z(r + 1, c), mid, z(r - 1, c));
            let n = [-gx, -gy, 1.0];
            let len = (n[0] * n[0] + n[1] * n[1] + 1.0).sqrt();
            let lit = (n[0] * sun[0] + n[1] * sun[1] + n[2] * sun[2]) / len;
            shade[r as usize * nc + c as usize] = lit.clamp(0.0, 1.0);
        }
    }
    shade
}

/// A round length near `target` (1, 2 or 5 times a power of ten).
fn round_length(target: Real) -> Real {
    let p = 10.0_f64.powf(target.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&l| l <= target)
        .unwrap_or(p)
}

/// The range of the finite `values` (0..1 when there are none).
fn finite_range(values: &[Real]) -> (Real, Real) {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if lo.is_finite() {
        (lo, hi.max(lo + 1e-12))
    } else {
        (0.0, 1.0)
    }
}

/// The width and height in pixels of a map of `ground` 800 pixels wide.
pub(crate) fn map_size(ground: &Raster) -> (u32, u32) {
    let (w_m, h_m) = (ground.ncols as Real, ground.nrows as Real);
    (800, ((800.0 * h_m / w_m) as u32).clamp(200, 1400))
}

pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Draws the cells of `ground` into `area` over its hillshade `shade`, each
/// tinted by `colour(cell)` where it gives one, with map coordinates on the
/// axes, an optional caption and a scale bar.
pub(crate) fn map_panel(
    area: &Area,
    caption: Option<&str>,
    ground: &Raster,
    shade: &[Real],
    colour: impl Fn(usize) -> Option<RGBColor>,
) -> Result<(), String> {
    let cell = ground.cell;
    let (w_m, h_m) = (ground.ncols as Real * cell, ground.nrows as Real * cell);
    let mut builder = ChartBuilder::on(area);
    if let Some(c) = caption {
        builder.caption(c, ("sans-serif", 20));
    }
    let mut chart = builder
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(90)
        .build_cartesian_2d(ground.x0..ground.x0 + w_m, ground.y0..ground.y0 + h_m)
        .map_err(|e| e.to_string())?;
    plain_axes(&mut chart, ("x (m)", "y (m)"), 14)?;
    chart
        .draw_series((0..ground.nrows * ground.ncols).map(|k| {
            let (row, col) = (k / ground.ncols, k % ground.ncols);
            let grey = shade[k];
            let (x, y) = ground.centre(row, col);
            let base = if grey.is_finite() {
                let g = (60.0 + 195.0 * grey) as u8;
                RGBColor(g, g, g)
            } else {
                WHITE
            };
            let tint = match colour(k) {
                Some(c) => {
                    let blend = |a: u8, b: u8| ((a as Real) * 0.8 + (b as Real) * 0.2) as u8;
                    RGBColor(blend(c.0, base.0), blend(c.1, base.1), blend(c.2, base.2))
                }
                None => base,
            };
            let h = 0.5 * cell;
            Rectangle::new([(x - h, y - h), (x + h, y + h)], tint.filled())
        }))
        .map_err(|e| e.to_string())?;
    // Scale bar, lower left.
    let length = round_length(0.25 * w_m);
    let (x0, y0) = (ground.x0 + 0.05 * w_m, ground.y0 + 0.05 * h_m);
    chart
        .draw_series([Rectangle::new(
            [
                (x0 - 0.01 * w_m, y0 - 0.02 * h_m),
                (x0 + length + 0.01 * w_m, y0 + 0.07 * h_m),
            ],
            WHITE.mix(0.8).filled(),
        )])
        .map_err(|e| e.to_string())?;
    chart
        .draw_series([PathElement::new(
            vec![(x0, y0), (x0 + length, y0)],
            BLACK.stroke_width(4),
        )])
        .map_err(|e| e.to_string())?;
    chart
        .draw_series([Text::new(
            format!("{length} m"),
            (x0, y0 + 0.055 * h_m),
            ("sans-serif", 16),
        )])
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// Draws into a bitmap of `size` titled `title`, then renames it to `path`.
pub(crate) fn titled_png(
    path: &Path,
    size: (u32, u32),
    title: &str,
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<(), String> {
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        titled(&root, title, draw)?;
        root.present().map_err(|e| e.to_string())?;
    }
    std::fs::rename(&tmp, path).map_err(|e| e.to_string())
}

/// Draws a picture of `size` titled `title`: its RGB bytes, row by row.
pub(crate) fn titled_picture(
    size: (u32, u32),
    title: &str,
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<Vec<u8>, String> {
    let mut rgb = vec![0u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        titled(&root, title, draw)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(rgb)
}

/// A white `root` with `title` on top, the rest drawn by `draw`.
fn titled(
    root: &Area,
    title: &str,
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<(), String> {
    register_font();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(title, ("sans-serif", 24))
        .map_err(|e| e.to_string())?;
    draw(&root)
}

/// A map of `values` (a raster's cells, NaN where nothing is drawn) over the
/// hillshade of `ground`, with a colour legend in `unit` over `range` (that
/// of the values when None) and a scale bar; map coordinates on the axes.
pub fn write_map_png(
    path: &Path,
    title: &str,
    ground: &Raster,
    values: &[Real],
    (unit, range): (&str, Option<(Real, Real)>),
) -> Result<(), String> {
    let (map_w, map_h) = map_size(ground);
    let (lo, hi) = range.unwrap_or_else(|| finite_range(values));
    let shade = hillshade(ground);
    titled_png(path, (map_w + 260, map_h + 110), title, |root| {
        let (map, bar) = root.split_horizontally(map_w + 110);
        map_panel(&map, None, ground, &shade, |k| {
            values[k]
                .is_finite()
                .then(|| sequential((values[k] - lo) / (hi - lo)))
        })?;
        colour_bar(&bar, Some(unit), (lo, hi), |v| {
            sequential((v - lo) / (hi - lo))
        })
    })
}

/// How a cell of a comparison came out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Neither simulated nor observed.
    None,
    /// Simulated and observed.
    Hit,
    /// Observed, not simulated.
    Miss,
    /// Simulated, not observed.
    FalseAlarm,
    /// Outside the observation.
    NotCovered,
}

/// A comparison with an observed event, side by side over the hillshade of
/// `ground`: the simulated `depth` (NaN where nothing is drawn) with the
/// edge of the `observed` area in black, and each cell's `outcome` (hits
/// green, misses blue, false alarms red).
pub fn write_comparison_png(
    path: &Path,
    title: &str,
    ground: &Raster,
    depth: &[Real],
    observed: &[bool],
    outcome: &[Outcome],
) -> Result<(), String> {
    let (map_w, map_h) = map_size(ground);
    let (lo, hi) = finite_range(depth);
    let shade = hillshade(ground);
    let (nr, nc) = (ground.nrows, ground.ncols);
    // A cell of the observed area with a neighbour outside it.
    let edge = |k: usize| {
        let (r, c) = (k / nc, k % nc);
        observed[k]
            && [(0, 1), (2, 1), (1, 0), (1, 2)].iter().any(|&(dr, dc)| {
                let (r2, c2) = ((r + dr).wrapping_sub(1), (c + dc).wrapping_sub(1));
                r2 >= nr || c2 >= nc || !observed[r2 * nc + c2]
            })
    };
    let width = 2 * (map_w + 110) + 150;
    titled_png(path, (width, map_h + 150), title, |root| {
        let (left, rest) = root.split_horizontally(map_w + 110);
        let (bar, right) = rest.split_horizontally(150);
        map_panel(
            &left,
            Some("simulated depth (m), observed outline in black"),
            ground,
            &shade,
            |k| {
                if edge(k) {
                    Some(BLACK)
                } else {
                    depth[k]
                        .is_finite()
                        .then(|| sequential((depth[k] - lo) / (hi - lo)))
                }
            },
        )?;
        colour_bar(&bar, Some("m"), (lo, hi), |v| {
            sequential((v - lo) / (hi - lo))
        })?;
        map_panel(
            &right,
            Some("hits (green), misses (blue), false alarms (red)"),
            ground,
            &shade,
            |k| match outcome[k] {
                Outcome::Hit => Some(RGBColor(0, 160, 60)),
                Outcome::Miss => Some(RGBColor(30, 90, 220)),
                Outcome::FalseAlarm => Some(RGBColor(220, 40, 30)),
                Outcome::None | Outcome::NotCovered => None,
            },
        )
    })
}
