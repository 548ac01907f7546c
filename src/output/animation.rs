//! The animation of a run, `animation.gif`, drawn from its frames on disk
//! (`output::frames`), so that a run at its end and `talus animate` on any
//! finished folder make it the same way. A 3D field run on a DEM is seen
//! from above:
//! the flow depth (or speed, or plastic strain) of the cells it covers over
//! the terrain's hillshade, with the colour bar and scale bar of the hazard
//! maps. Every other run is seen from the side (x-z): the soil particles
//! coloured by speed or plastic strain, the boundary particles grey in 2D,
//! the measured free surface where the case has one. The colour scale is
//! fixed over the run (its maximum from the series, the hazard map or the
//! last frame) and the clock is in the title.
//!
//! Frames are read, drawn and encoded one at a time: memory holds one frame
//! and one picture whatever the run's length. The GIF encoder (the `gif`
//! crate, one palette for the film) writes to a temporary name renamed into
//! place at the end, as every output.

use super::plot::{
    Area, colour_bar, draw_crosses, hillshade, legend, map_panel, map_size, plain_axes, sequential,
    titled_picture,
};
use crate::folder::read_case;
use crate::output::frames::{self, Frame};
use anyhow::{Context, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use plotters::prelude::*;
use std::fs::File;
use std::io::{BufWriter, IsTerminal};
use std::path::{Path, PathBuf};
use talus_sim::case::{Case, FrameFormat, Setup};
use talus_sim::hazard::footprint;
use talus_sim::terrain::raster::Raster;
use talus_solver::measure;
use talus_solver::space::{Real, Vector};

/// The animation's name in the run folder.
pub const FILE: &str = "animation.gif";

/// What the colours of an animation show.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Quantity {
    /// The flow depth, m (3D field runs).
    Depth,
    /// The particles' speed, m/s.
    Speed,
    /// The accumulated plastic strain.
    Strain,
}

impl Quantity {
    fn label(self) -> (&'static str, &'static str) {
        match self {
            Quantity::Depth => ("flow depth", "m"),
            Quantity::Speed => ("speed", "m/s"),
            Quantity::Strain => ("plastic strain", "-"),
        }
    }
}

/// How `talus animate` (and a run at its end) draws.
pub struct Options {
    /// None: depth for 3D field runs, speed otherwise.
    pub quantity: Option<Quantity>,
    /// Frames per second of the animation.
    pub fps: Real,
    /// Replaces the DEM path of the run's settings (3D field runs).
    pub dem: Option<PathBuf>,
    /// No progress bar (there is none either where stderr is not a terminal).
    pub quiet: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            quantity: None,
            fps: 10.0,
            dem: None,
            quiet: true,
        }
    }
}

/// Draws the animation of the run in `dir` into `dir/animation.gif`.
pub fn animate(dir: &Path, opts: &Options) -> anyhow::Result<PathBuf> {
    if !(opts.fps > 0.0 && opts.fps <= 100.0) {
        bail!("--fps {}: expected frames per second in (0, 100]", opts.fps);
    }
    let (_, case) = read_case(dir)?;
    if case.output.frames == FrameFormat::None {
        bail!(
            "{}: the run wrote no frames (output.frames = \"none\"): nothing to animate",
            dir.display()
        );
    }
    let times = frames::list(dir)?;
    if times.is_empty() {
        bail!(
            "{}: no frames to animate (series.csv is empty)",
            dir.display()
        );
    }
    let map = match case.setup() {
        Setup::Field { terrain, .. } => {
            case.dimension == 3 && (terrain.dem.is_some() || opts.dem.is_some())
        }
        Setup::Tank { .. } => false,
    };
    let quantity = opts.quantity.unwrap_or(if map {
        Quantity::Depth
    } else {
        Quantity::Speed
    });
    let last = frames::read(&times[times.len() - 1].1)?;
    let top = match quantity {
        Quantity::Speed => frames::series_column(dir, "max_speed")?
            .into_iter()
            .fold(0.0, Real::max),
        Quantity::Strain => last.soil().map(|i| last.adps[i]).fold(0.0, Real::max),
        Quantity::Depth if map => largest_depth(dir)?,
        Quantity::Depth => bail!(
            "--quantity depth: a map of 3D field runs; this run is drawn from the side \
             (speed or strain)"
        ),
    };
    let range = (0.0, top.max(1e-9));
    let view = if map {
        View::Map(MapView::new(dir, &case, opts.dem.as_deref())?)
    } else {
        let first = frames::read(&times[0].1)?;
        let walls = frames::boundary(dir)?;
        View::Side(SideView::new(&case, &first, &last, walls.as_ref())?)
    };
    let digits = (-case.time.output_interval.log10().floor()).max(0.0) as usize;
    let path = dir.join(FILE);
    let mut film = Film::create(&path, view.size(), opts.fps)?;
    let bar = ProgressBar::new(times.len() as u64);
    if opts.quiet || !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} frames drawn [{elapsed_precise}, ETA {eta}]",
        )
        .expect("valid template"),
    );
    for (k, (t, file)) in times.iter().enumerate() {
        bar.inc(1);
        let frame = frames::read(file)?;
        let title = format!(
            "{}: {} at t = {t:.digits$} s",
            case.name,
            quantity.label().0
        );
        let picture = view
            .paint(&frame, quantity, range, &title)
            .map_err(|e| anyhow::anyhow!("{}: drawing frame {k}: {e}", path.display()))?;
        // The last picture stays two seconds.
        let hold = if k + 1 == times.len() { 2.0 } else { 0.0 };
        film.push(&picture, hold)?;
    }
    bar.finish_and_clear();
    film.finish()?;
    Ok(path)
}

/// The largest value of the run's `max_depth` raster.
fn largest_depth(dir: &Path) -> anyhow::Result<Real> {
    let path = ["asc", "tif"]
        .map(|e| dir.join(format!("max_depth.{e}")))
        .into_iter()
        .find(|p| p.is_file())
        .with_context(|| format!("{}: no max_depth.asc or .tif", dir.display()))?;
    let raster = Raster::read(&path)?;
    Ok(raster
        .values
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0, |a: Real, &b| a.max(b)))
}

/// A GIF written picture by picture, renamed into place by `finish`. Its
/// 256 colours are learnt once, from the first picture (NeuQuant, the
/// `color_quant` crate): every picture holds the whole colour bar and the
/// background, so one palette serves them all, the colours do not flicker
/// from picture to picture, and the learning (most of the cost when done
/// per picture) is paid once.
struct Film {
    file: Option<BufWriter<File>>,
    encoder: Option<(gif::Encoder<BufWriter<File>>, color_quant::NeuQuant)>,
    /// Palette index of each colour met so far (RGB packed in a u32).
    known: std::collections::HashMap<u32, u8>,
    tmp: PathBuf,
    path: PathBuf,
    size: (u16, u16),
    /// Hundredths of a second per picture.
    delay: u16,
}

impl Film {
    fn create(path: &Path, (w, h): (u32, u32), fps: Real) -> anyhow::Result<Film> {
        let tmp = path.with_extension("gif.tmp");
        let file = File::create(&tmp).with_context(|| format!("cannot write {}", tmp.display()))?;
        Ok(Film {
            file: Some(BufWriter::new(file)),
            encoder: None,
            known: Default::default(),
            tmp,
            path: path.to_path_buf(),
            size: (w.min(u16::MAX as u32) as u16, h.min(u16::MAX as u32) as u16),
            delay: (100.0 / fps).round().max(1.0) as u16,
        })
    }

    /// Adds an RGB picture of the film's size, shown `hold` seconds longer.
    fn push(&mut self, rgb: &[u8], hold: Real) -> anyhow::Result<()> {
        let written = self.write(rgb, hold);
        written.map_err(|e| {
            let _ = std::fs::remove_file(&self.tmp);
            anyhow::anyhow!("cannot write {}: {e}", self.path.display())
        })
    }

    fn write(&mut self, rgb: &[u8], hold: Real) -> Result<(), gif::EncodingError> {
        let (w, h) = self.size;
        if self.encoder.is_none() {
            let rgba: Vec<u8> = rgb
                .chunks_exact(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect();
            let quant = color_quant::NeuQuant::new(10, 256, &rgba);
            let file = self.file.take().expect("the file until the first picture");
            let mut encoder = gif::Encoder::new(file, w, h, &quant.color_map_rgb())?;
            encoder.set_repeat(gif::Repeat::Infinite)?;
            self.encoder = Some((encoder, quant));
        }
        let (encoder, quant) = self.encoder.as_mut().expect("created above");
        let known = &mut self.known;
        // Runs of one colour (the background) skip the lookup.
        let mut last = (u32::MAX, 0u8);
        let indices: Vec<u8> = rgb
            .chunks_exact(3)
            .map(|p| {
                let key = u32::from_le_bytes([p[0], p[1], p[2], 0]);
                if key != last.0 {
                    let index = *known
                        .entry(key)
                        .or_insert_with(|| quant.index_of(&[p[0], p[1], p[2], 255]) as u8);
                    last = (key, index);
                }
                last.1
            })
            .collect();
        let mut frame = gif::Frame::from_indexed_pixels(w, h, indices, None);
        frame.delay = self.delay + (100.0 * hold) as u16;
        encoder.write_frame(&frame)
    }

    fn finish(self) -> anyhow::Result<()> {
        let written = match self.encoder {
            Some((encoder, _)) => encoder
                .into_inner()
                .map_err(std::io::Error::other)
                .and_then(|w| w.into_inner().map_err(|e| e.into_error()))
                .and_then(|f| f.sync_all())
                .and_then(|()| std::fs::rename(&self.tmp, &self.path)),
            None => Err(std::io::Error::other("no picture")),
        };
        written.map_err(|e| {
            let _ = std::fs::remove_file(&self.tmp);
            anyhow::anyhow!("cannot write {}: {e}", self.path.display())
        })
    }
}

/// How a frame is seen.
enum View {
    Map(MapView),
    Side(SideView),
}

impl View {
    fn size(&self) -> (u32, u32) {
        match self {
            View::Map(m) => {
                let (w, h) = map_size(&m.ground);
                (w + 260, h + 110)
            }
            View::Side(s) => (s.plot.0 + 260, s.plot.1 + 110),
        }
    }

    fn paint(
        &self,
        frame: &Frame,
        quantity: Quantity,
        range: (Real, Real),
        title: &str,
    ) -> Result<Vec<u8>, String> {
        let colour = |v: Real| sequential((v - range.0) / (range.1 - range.0));
        let unit = quantity.label().1;
        let split = match self {
            View::Map(m) => map_size(&m.ground).0 + 110,
            View::Side(s) => s.plot.0 + 110,
        };
        titled_picture(self.size(), title, |root: &Area| {
            let (picture, bar) = root.split_horizontally(split);
            match self {
                View::Map(m) => {
                    let values = m.cells(frame, quantity);
                    map_panel(&picture, None, &m.ground, &m.shade, |k| {
                        values[k].is_finite().then(|| colour(values[k]))
                    })?
                }
                View::Side(s) => s.draw(&picture, frame, |i| colour(value(frame, quantity, i)))?,
            }
            colour_bar(&bar, Some(unit), range, colour)
        })
    }
}

/// Particle `i`'s value of `quantity` (speed or strain).
fn value(frame: &Frame, quantity: Quantity, i: usize) -> Real {
    match quantity {
        Quantity::Strain => frame.adps[i],
        _ => frame.speed(i),
    }
}

/// A 3D field run from above: the terrain's grid and hillshade.
struct MapView {
    ground: Raster,
    shade: Vec<Real>,
    dx: Real,
    threshold: Real,
}

impl MapView {
    fn new(dir: &Path, case: &Case, dem: Option<&Path>) -> anyhow::Result<MapView> {
        let Setup::Field { terrain, .. } = case.setup() else {
            unreachable!("a map of a field run")
        };
        let path = dem.or(terrain.dem.as_deref()).with_context(|| {
            format!(
                "{}: settings.terrain has no `dem`",
                dir.join("summary.json").display()
            )
        })?;
        if !path.is_file() {
            bail!(
                "{}: the run's DEM (summary.json settings.terrain.dem, relative to where the run \
                 was started) is not there; run from that folder or give --dem FILE",
                path.display()
            );
        }
        let ground = Raster::read(path)?;
        Ok(MapView {
            shade: hillshade(&ground),
            ground,
            dx: case.resolution.dx,
            threshold: case.output.depth_threshold,
        })
    }

    /// The value of `quantity` on each cell the flow covers at least
    /// `output.depth_threshold` deep, NaN elsewhere: the depth from each
    /// soil particle's footprint (side dx, volume dx^3, as the hazard
    /// maps), the largest speed or strain of the particles over the cell.
    fn cells(&self, frame: &Frame, quantity: Quantity) -> Vec<Real> {
        let g = &self.ground;
        let mut depth = vec![0.0; g.ncols * g.nrows];
        let mut most = vec![0.0 as Real; depth.len()];
        let share = self.dx.powi(3) / (g.cell * g.cell);
        for i in frame.soil() {
            let [x, y, z] = frame.x[i];
            let v = value(frame, quantity, i);
            footprint::<3>(g, &Vector::<3>::new(x, y, z), self.dx, |cell, fraction| {
                depth[cell] += share * fraction;
                most[cell] = most[cell].max(v);
            });
        }
        depth
            .iter()
            .zip(most)
            .map(|(&d, m)| match quantity {
                _ if d < self.threshold => Real::NAN,
                Quantity::Depth => d,
                _ => m,
            })
            .collect()
    }
}

/// A run from the side: the x-z extent of the run's particles.
struct SideView {
    x: (Real, Real),
    z: (Real, Real),
    /// The plot's size in pixels.
    plot: (u32, u32),
    /// The particles' radius in pixels.
    radius: i32,
    /// The boundary particles drawn (2D: a 3D tank's side walls would hide
    /// the soil), where the frames have them apart (`frames::boundary`).
    walls: Vec<[Real; 3]>,
    /// Draw the boundary particles the frames hold (frames of runs that
    /// wrote the boundary into each).
    boundary: bool,
    measured: Option<Vec<(Real, Real)>>,
}

impl SideView {
    /// The extent of every particle of the first frame, of the boundary's
    /// and of the soil of the last, with a margin.
    fn new(
        case: &Case,
        first: &Frame,
        last: &Frame,
        boundary: Option<&Frame>,
    ) -> anyhow::Result<SideView> {
        let walls = boundary.map_or(&[][..], |b| &b.x[..]);
        let points = (0..first.x.len())
            .map(|i| first.x[i])
            .chain(walls.iter().copied())
            .chain(last.soil().map(|i| last.x[i]));
        let (mut x, mut z) = (
            (Real::INFINITY, Real::NEG_INFINITY),
            (Real::INFINITY, Real::NEG_INFINITY),
        );
        for [px, _, pz] in points {
            x = (x.0.min(px), x.1.max(px));
            z = (z.0.min(pz), z.1.max(pz));
        }
        if !(x.0 < x.1 && z.0 < z.1) {
            bail!("the frames hold no extent to draw");
        }
        let dx = case.resolution.dx;
        let pad = |(a, b): (Real, Real)| (a - dx, b + 0.04 * (b - a) + dx);
        let (x, z) = (pad(x), pad(z));
        let width = 900u32;
        let height = ((width as Real * (z.1 - z.0) / (x.1 - x.0)) as u32).clamp(250, 700);
        let pixels_per_metre = (width as Real / (x.1 - x.0)).min(height as Real / (z.1 - z.0));
        let measured = match case.reference.as_ref().and_then(|r| r.surface.as_ref()) {
            Some(p) if p.is_file() => Some(measure::read_points(p).map_err(anyhow::Error::msg)?),
            _ => None,
        };
        Ok(SideView {
            x,
            z,
            plot: (width, height),
            radius: ((0.5 * dx * pixels_per_metre).round() as i32).max(1),
            walls: if case.dimension == 2 {
                walls.to_vec()
            } else {
                Vec::new()
            },
            boundary: case.dimension == 2,
            measured,
        })
    }

    fn draw(
        &self,
        area: &Area,
        frame: &Frame,
        colour: impl Fn(usize) -> RGBColor,
    ) -> Result<(), String> {
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(self.x.0..self.x.1, self.z.0..self.z.1)
            .map_err(|e| e.to_string())?;
        plain_axes(&mut chart, ("x (m)", "z (m)"), 14)?;
        let dot = |i: usize, c: RGBColor| {
            Circle::new((frame.x[i][0], frame.x[i][2]), self.radius, c.filled())
        };
        if self.boundary {
            let grey = RGBColor(170, 170, 170);
            let at = |x: &[Real; 3]| Circle::new((x[0], x[2]), self.radius, grey.filled());
            let held = (0..frame.x.len()).filter(|&i| !frame.soil[i]);
            chart
                .draw_series(self.walls.iter().chain(held.map(|i| &frame.x[i])).map(at))
                .map_err(|e| e.to_string())?;
        }
        chart
            .draw_series(frame.soil().map(|i| dot(i, colour(i))))
            .map_err(|e| e.to_string())?;
        if let Some(m) = &self.measured {
            draw_crosses(&mut chart, m, RED.to_rgba(), "experiment: final surface")?;
            legend(&mut chart, 14)?;
        }
        Ok(())
    }
}
