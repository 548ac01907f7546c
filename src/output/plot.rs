//! PNG plot of the final deposit: particles, the simulated free surface and
//! unmoved region, and the measured points (plotters, bitmap backend, with an
//! embedded DejaVu Sans so that it runs on machines without system fonts).

use crate::measure::Profile;
use crate::space::Real;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_font() {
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

pub fn write_profile_png(path: &Path, plot: &ProfilePlot) -> Result<(), String> {
    register_font();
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
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(plot.title, ("sans-serif", 26))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x_max, 0.0..z_max)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("z (m)")
            .label_style(("sans-serif", 18))
            .draw()
            .map_err(|e| e.to_string())?;
        let moved = RGBColor(240, 170, 90);
        let still = RGBColor(120, 150, 200);
        chart
            .draw_series(plot.particles.iter().map(|&(x, z, m)| {
                Circle::new((x, z), 1, if m { moved.filled() } else { still.filled() })
            }))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(line(plot.surface), BLACK.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label("talus free surface")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        if let Some(f) = plot.failure {
            chart
                .draw_series(LineSeries::new(line(f), BLUE.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label("talus unmoved region")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        }
        if let Some(m) = plot.measured_surface {
            chart
                .draw_series(m.iter().map(|&p| Cross::new(p, 6, RED.stroke_width(2))))
                .map_err(|e| e.to_string())?
                .label("experiment: surface")
                .legend(|(x, y)| Cross::new((x + 10, y), 6, RED.stroke_width(2)));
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
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 18))
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    std::fs::rename(&tmp, path).map_err(|e| e.to_string())
}
