//! `aviary report FILE.mcap`: thesis-style figures of a recording, drawn from the
//! recording alone (its `aviary.run` metadata holds the effective scenario), as SVG
//! and PNG, with an `index.html` that shows them beside the run summary.
//!
//! Each figure kind is one file implementing [`Figure`] (it turns the run's data into a
//! backend-free [`plot::Plot`]) and one line of [`FIGURES`]; `render.rs` draws every
//! plot the same way to both formats.

pub mod data;
pub mod distance;
pub mod fleet;
pub mod formation;
pub mod geometry;
pub mod goal_region;
pub mod html;
pub mod modes;
pub mod paths;
pub mod plot;
pub mod render;
pub mod separation;
pub mod speed;
pub mod swarm_data;
pub mod swarm_paths;
pub mod tracking;

#[cfg(test)]
mod swarm_tests;

use std::path::{Path, PathBuf};
use std::time::Instant;

use data::RunData;
use plot::Plot;

/// One kind of figure.
pub trait Figure: Sync {
    /// File stem (`paths` → `paths.svg`, `paths.png`).
    fn name(&self) -> &'static str;
    /// One sentence under the figure in `index.html`: what its lines mean.
    fn caption(&self) -> &'static str;
    /// The figure of this run, or `None` when it does not apply (e.g. one vehicle for
    /// an inter-vehicle figure).
    fn build(&self, run: &RunData) -> Option<Plot>;
}

/// Every figure kind, in the order the report shows them. A later chapter adds its
/// figure (coverage, tunnel sections) as one file and one line here. The per-vehicle
/// figures do not apply to a swarm run, the swarm ones (ch. 8) only to one.
pub const FIGURES: &[&dyn Figure] = &[
    &paths::Paths,
    &distance::Distance,
    &speed::Speed,
    &modes::Modes,
    &tracking::Tracking,
    &fleet::Fleet,
    &swarm_paths::SwarmPaths,
    &separation::Separation,
    &formation::Formation,
    &goal_region::GoalRegion,
];

/// Image formats to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Svg,
    Png,
    Both,
}

impl Format {
    fn svg(self) -> bool {
        matches!(self, Format::Svg | Format::Both)
    }
    fn png(self) -> bool {
        matches!(self, Format::Png | Format::Both)
    }
}

/// Figure size in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    pub width: u32,
    pub height: u32,
}

/// Bounds of `--size` (each side) [px].
pub const MIN_SIDE: u32 = 320;
pub const MAX_SIDE: u32 = 8000;

impl std::str::FromStr for Size {
    type Err = String;
    fn from_str(s: &str) -> Result<Size, String> {
        let (w, h) = s
            .split_once(['x', 'X'])
            .ok_or_else(|| format!("`{s}`: expected WIDTHxHEIGHT, e.g. 1200x800"))?;
        let side = |v: &str| -> Result<u32, String> {
            let n: u32 = v
                .trim()
                .parse()
                .map_err(|_| format!("`{s}`: `{v}` is not a whole number of pixels"))?;
            if (MIN_SIDE..=MAX_SIDE).contains(&n) {
                Ok(n)
            } else {
                Err(format!(
                    "`{s}`: each side must be {MIN_SIDE}..={MAX_SIDE} px"
                ))
            }
        };
        Ok(Size {
            width: side(w)?,
            height: side(h)?,
        })
    }
}

/// `aviary report` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct ReportArgs {
    /// Recording (MCAP) written by `aviary run`.
    pub file: PathBuf,
    /// Output directory (default: FILE without `.mcap`, plus `-report`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Image formats.
    #[arg(long, value_enum, default_value = "both")]
    pub format: Format,
    /// Size of every figure, WIDTHxHEIGHT in pixels.
    #[arg(long, default_value = "1200x800")]
    pub size: Size,
}

/// `aviary report` failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    #[error("{message}")]
    Open { message: String },
    #[error("{path} is an MCAP file without `aviary.run` metadata: not an Aviary recording")]
    NotAviary { path: String },
    #[error("recording {path} is truncated or damaged: {message}")]
    Damaged { path: String, message: String },
    #[error("recording {path}: its scenario does not load in this build: {message}")]
    Scenario { path: String, message: String },
    #[error("recording {path}: {message}")]
    Channel { path: String, message: String },
    #[error("drawing figure `{figure}`: {message}")]
    Draw { figure: String, message: String },
    #[error("writing {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl ReportError {
    /// The recording (or its path) is at fault, not this program: exit code 2.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, ReportError::Draw { .. } | ReportError::Write { .. })
    }
}

/// One written figure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WrittenFigure {
    pub name: &'static str,
    pub title: String,
    pub caption: &'static str,
    /// File names inside the output directory.
    pub svg: Option<String>,
    pub png: Option<String>,
}

/// What `report` wrote.
#[derive(Debug, Clone)]
pub struct ReportOutput {
    pub dir: PathBuf,
    pub index: PathBuf,
    pub figures: Vec<WrittenFigure>,
    /// Reading the recording / drawing and writing [s].
    pub read_s: f64,
    pub draw_s: f64,
}

/// Default output directory of a recording.
pub fn default_out(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording".into());
    file.with_file_name(format!("{stem}-report"))
}

/// Reads the recording, writes every applicable figure and `index.html`.
pub fn report(args: &ReportArgs) -> Result<ReportOutput, ReportError> {
    let t0 = Instant::now();
    let run = RunData::load(&args.file, true)?;
    let read_s = t0.elapsed().as_secs_f64();
    let dir = args.out.clone().unwrap_or_else(|| default_out(&args.file));
    let write_err = |path: &Path| {
        let path = path.to_path_buf();
        move |source| ReportError::Write { path, source }
    };
    std::fs::create_dir_all(&dir).map_err(write_err(&dir))?;
    let size = (args.size.width, args.size.height);

    let t1 = Instant::now();
    let plots: Vec<(&dyn Figure, Plot)> = FIGURES
        .iter()
        .filter_map(|f| f.build(&run).map(|p| (*f, p)))
        .collect();
    // Figures are independent: draw them on every core.
    let results: Vec<Result<WrittenFigure, ReportError>> = std::thread::scope(|s| {
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(4);
        let chunks: Vec<Vec<&(&dyn Figure, Plot)>> = (0..threads)
            .map(|k| plots.iter().skip(k).step_by(threads).collect())
            .collect();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                let dir = &dir;
                s.spawn(move || {
                    chunk
                        .into_iter()
                        .map(|(f, p)| write_figure(*f, p, dir, size, args.format))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut out: Vec<(usize, Result<WrittenFigure, ReportError>)> = Vec::new();
        for (k, h) in handles.into_iter().enumerate() {
            let rs = h.join().unwrap_or_else(|_| {
                vec![Err(ReportError::Draw {
                    figure: "?".into(),
                    message: "the drawing thread panicked".into(),
                })]
            });
            for (j, r) in rs.into_iter().enumerate() {
                out.push((k + j * threads, r));
            }
        }
        out.sort_by_key(|(i, _)| *i);
        out.into_iter().map(|(_, r)| r).collect()
    });
    let figures = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    let index = dir.join("index.html");
    let page = html::page(&run, &args.file, &figures, size);
    std::fs::write(&index, page).map_err(write_err(&index))?;
    Ok(ReportOutput {
        dir,
        index,
        figures,
        read_s,
        draw_s: t1.elapsed().as_secs_f64(),
    })
}

fn write_figure(
    f: &dyn Figure,
    plot: &Plot,
    dir: &Path,
    size: (u32, u32),
    format: Format,
) -> Result<WrittenFigure, ReportError> {
    let mut plot = plot.clone();
    let colors = render::assign_colors(&mut plot);
    let draw_err = |e: render::DrawError| ReportError::Draw {
        figure: f.name().to_string(),
        message: e.0,
    };
    let mut out = WrittenFigure {
        name: f.name(),
        title: plot.title.clone(),
        caption: f.caption(),
        svg: None,
        png: None,
    };
    if format.svg() {
        let name = format!("{}.svg", f.name());
        let path = dir.join(&name);
        let text = render::svg(&plot, &colors, size).map_err(draw_err)?;
        std::fs::write(&path, text).map_err(|source| ReportError::Write { path, source })?;
        out.svg = Some(name);
    }
    if format.png() {
        let name = format!("{}.png", f.name());
        render::png(&plot, &colors, size, &dir.join(&name)).map_err(draw_err)?;
        out.png = Some(name);
    }
    Ok(out)
}

/// Name of a navigation mode value under the run's strategy: the thesis numbers its
/// modes per chapter (ch. 5: M1 pursuit, M2 avoidance; ch. 4 the other way round).
pub fn mode_name(run: &RunData, mode: u32) -> String {
    use aviary_interfaces::msgs::{MODE_OBSTACLE_AVOIDANCE, MODE_PURE_PURSUIT};
    let ch4 = run.scenario.strategy.kind == aviary_planning::strategies::REACTIVE_CH4;
    match (mode, ch4) {
        (MODE_PURE_PURSUIT, false) => "M1 pursuit".into(),
        (MODE_OBSTACLE_AVOIDANCE, false) => "M2 avoidance".into(),
        (MODE_PURE_PURSUIT, true) => "M2 pursuit".into(),
        (MODE_OBSTACLE_AVOIDANCE, true) => "M1 avoidance".into(),
        (m, _) => format!("mode {m}"),
    }
}

/// Series longer than this are thinned (every k-th point, and the last) for drawing.
pub const MAX_POINTS: usize = 50_000;

/// `points`, thinned to at most about [`MAX_POINTS`].
pub fn thin(points: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    if points.len() <= MAX_POINTS {
        return points;
    }
    let k = points.len().div_ceil(MAX_POINTS);
    let last = points.len() - 1;
    points
        .into_iter()
        .enumerate()
        .filter(|(i, _)| i % k == 0 || *i == last)
        .map(|(_, p)| p)
        .collect()
}
