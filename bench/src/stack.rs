//! Whole-stack benchmarks: the real `aviary run` process group (sim, sensing, planning,
//! control, recorder) on the default scenario, measured from its own recording.
//!
//! - `rtf`: real-time factor (simulated time / wall time of the lockstep loop, from the
//!   recorded `/stats`) over repeated runs — median and spread.
//! - `recorder`: sustained MB/s the recorder takes into MCAP (zstd) while a run is going,
//!   for growing camera resolutions and rates, and the proof that nothing was dropped:
//!   every channel's per-publisher sequence numbers are contiguous from 0 and the state
//!   and cloud counts are exactly what the schedule publishes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{bail, Context, Result};
use aviary_interfaces::msgs::{CloudHeader, Header, RunStats};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::zero_copy::from_bytes;

/// Median and range of repeated whole-run measurements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    pub n: usize,
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    pub fn of(values: &[f64]) -> Spread {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let median = match n {
            0 => f64::NAN,
            _ if n % 2 == 1 => v[n / 2],
            _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
        };
        Spread {
            n,
            median,
            min: v.first().copied().unwrap_or(f64::NAN),
            max: v.last().copied().unwrap_or(f64::NAN),
        }
    }
}

/// One finished run, read back from its MCAP.
#[derive(Debug, Clone)]
pub struct RunRecord {
    pub stats: RunStats,
    /// Payload bytes per channel (CDR body, without the 4-byte header).
    pub bytes: BTreeMap<String, u64>,
    pub messages: BTreeMap<String, u64>,
    /// Sequence gaps found (must be 0).
    pub gaps: u64,
    /// Size of the MCAP file.
    pub file_bytes: u64,
}

impl RunRecord {
    pub fn rtf(&self) -> f64 {
        self.stats.sim_ns as f64 / self.stats.wall_ns.max(1) as f64
    }

    pub fn total_bytes(&self) -> u64 {
        self.bytes.values().sum()
    }

    /// Payload MB/s the recorder ingested during the lockstep loop.
    pub fn ingest_mb_s(&self) -> f64 {
        self.total_bytes() as f64 / (self.stats.wall_ns.max(1) as f64 * 1e-9) / 1e6
    }
}

pub fn aviary_exe() -> Result<PathBuf> {
    let exe = std::env::current_exe().context("locating this executable")?;
    let dir = exe.parent().context("executable directory")?;
    let aviary = dir.join("aviary");
    if !aviary.is_file() {
        bail!(
            "{} not found: build the workspace (cargo build --release)",
            aviary.display()
        );
    }
    Ok(aviary)
}

/// Runs `aviary run scenario` in its own namespace, recording to `record`.
pub fn run_once(scenario: &Path, run: &str, record: &Path) -> Result<RunRecord> {
    run_with(scenario, run, record, &[])
}

/// [`run_once`] with extra `aviary run` arguments (`--no-foxglove`).
pub fn run_with(scenario: &Path, run: &str, record: &Path, extra: &[&str]) -> Result<RunRecord> {
    let status = Command::new(aviary_exe()?)
        .arg("run")
        .arg(scenario)
        .args(["--run", run, "--record"])
        .arg(record)
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .context("starting aviary")?;
    // The run's outcome (goal reached …) does not matter here, only that it recorded.
    if status.code().is_none() {
        bail!("aviary run {} ended by a signal", scenario.display());
    }
    read_record(record)
}

/// Reads stats, per-channel payload sizes and sequence continuity from a recording.
pub fn read_record(path: &Path) -> Result<RunRecord> {
    let data = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let mut stats = None;
    let mut bytes: BTreeMap<String, u64> = BTreeMap::new();
    let mut messages: BTreeMap<String, u64> = BTreeMap::new();
    let mut next_seq: BTreeMap<String, u64> = BTreeMap::new();
    let mut gaps = 0u64;
    let hsize = std::mem::size_of::<Header>();
    for m in mcap::MessageStream::new(&data).context("not an MCAP file")? {
        let m = m.context("bad MCAP record")?;
        // Only Aviary's raw channels (the Foxglove ones carry protobuf, no Header).
        if aviary_interfaces::topics::parse_relative(&m.channel.topic).is_none() {
            continue;
        }
        let topic = m.channel.topic.clone();
        let body = m.data.get(4..).unwrap_or_default();
        *bytes.entry(topic.clone()).or_default() += body.len() as u64;
        *messages.entry(topic.clone()).or_default() += 1;
        // Every message starts with a Header (clouds: their CloudHeader does).
        let header = if topic.ends_with("/cloud") {
            body.get(..std::mem::size_of::<CloudHeader>())
                .and_then(from_bytes::<CloudHeader>)
                .map(|c| c.header)
        } else {
            body.get(..hsize).and_then(from_bytes::<Header>)
        };
        let Some(h) = header else {
            bail!("{}: a message on {topic} has no header", path.display());
        };
        // Events have several publishers (sim, planning): sequences count per
        // publisher, so only single-publisher channels are checked for gaps.
        if !topic.ends_with("events") {
            let want = next_seq.entry(topic.clone()).or_insert(0);
            if h.seq != *want {
                gaps += h.seq.abs_diff(*want);
            }
            *want = h.seq + 1;
        }
        if topic == "/stats" {
            stats = body.get(..).and_then(from_bytes::<RunStats>);
        }
    }
    let stats = stats.with_context(|| format!("{}: no /stats message", path.display()))?;
    Ok(RunRecord {
        stats,
        bytes,
        messages,
        gaps,
        file_bytes: std::fs::metadata(path).map(|m| m.len()).unwrap_or(0),
    })
}

/// The default scenario with its camera changed (text edit of the shipped file, so
/// everything else is exactly the default).
pub fn camera_variant(dir: &Path, width: u32, height: u32, rate_hz: f64) -> Result<PathBuf> {
    let base = default_scenario()?;
    let text = std::fs::read_to_string(&base)?;
    let edited = text
        .replacen("width = 160", &format!("width = {width}"), 1)
        .replacen("height = 120", &format!("height = {height}"), 1)
        .replacen("rate_hz = 30.0", &format!("rate_hz = {rate_hz:.1}"), 1);
    let path = dir.join(format!("camera-{width}x{height}-{rate_hz}.toml"));
    std::fs::write(&path, &edited)?;
    Scenario::from_file(&path).with_context(|| format!("variant {}", path.display()))?;
    Ok(path)
}

/// `sim/scenarios/default.toml` of this checkout.
pub fn default_scenario() -> Result<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../sim/scenarios/default.toml");
    if !p.is_file() {
        bail!("{} not found", p.display());
    }
    Ok(p)
}

/// Scratch directory for recordings, removed on drop.
pub struct Scratch(pub PathBuf);

impl Scratch {
    pub fn new(tag: &str) -> Result<Scratch> {
        let dir = std::env::temp_dir().join(format!("aviary-bench-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        Ok(Scratch(dir))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `aviary-bench rtf` arguments.
#[derive(Debug, clap::Args)]
pub struct RtfArgs {
    /// Runs of the default scenario.
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// One run: a smoke test of the harness.
    #[arg(long)]
    pub quick: bool,
    /// The recorder's cost of its Foxglove channels: alternate runs with them (the
    /// default) and with `--no-foxglove`, `--runs` of each, and compare the medians.
    #[arg(long, conflicts_with = "view_ab")]
    pub foxglove_ab: bool,
    /// The live view's cost with no client connected: alternate runs with `--view`
    /// (on a free port) and without, `--runs` of each, and compare the medians.
    #[arg(long)]
    pub view_ab: bool,
}

/// `aviary-bench recorder` arguments.
#[derive(Debug, clap::Args)]
pub struct RecorderArgs {
    /// Only the default camera: a smoke test of the harness.
    #[arg(long)]
    pub quick: bool,
}

pub fn run_rtf(a: &RtfArgs) -> Result<()> {
    let runs = if a.quick { 1 } else { a.runs.max(1) };
    if a.foxglove_ab {
        let (with, without) = rtf_foxglove_ab(runs)?;
        print_foxglove_ab(&with, &without);
    } else if a.view_ab {
        let (with, without) = rtf_ab(runs, "view", &["--view", "127.0.0.1:0"], &[])?;
        print_ab(
            ("with --view, no client", &with),
            ("without --view", &without),
        );
    } else {
        print_rtf(&rtf(runs)?);
    }
    Ok(())
}

/// `rtf --foxglove-ab`: `runs` pairs of runs of the default scenario, alternating
/// with the Foxglove channels and without (`--no-foxglove`) so both see the same
/// machine noise. Returns (with, without).
pub fn rtf_foxglove_ab(runs: usize) -> Result<(Vec<RunRecord>, Vec<RunRecord>)> {
    rtf_ab(runs, "fox", &[], &["--no-foxglove"])
}

/// `runs` pairs of runs of the default scenario, alternating the extra `aviary run`
/// arguments `a` and `b` (and which goes first) so both see the same machine noise.
/// Returns (a, b).
pub fn rtf_ab(
    runs: usize,
    tag: &str,
    a: &[&str],
    b: &[&str],
) -> Result<(Vec<RunRecord>, Vec<RunRecord>)> {
    let scratch = Scratch::new(&format!("rtf-{tag}"))?;
    let scenario = default_scenario()?;
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for i in 0..runs {
        // Alternate which goes first, so neither always runs on a warmer cache.
        let order: [bool; 2] = if i % 2 == 0 {
            [true, false]
        } else {
            [false, true]
        };
        for first in order {
            let side = if first { "a" } else { "b" };
            let record = scratch.0.join(format!("rtf-{tag}-{side}-{i}.mcap"));
            let run = format!("bench-{}-{side}{i}", std::process::id());
            let extra = if first { a } else { b };
            let r = run_with(&scenario, &run, &record, extra)?;
            if r.gaps != 0 {
                bail!(
                    "run {i} ({tag}, {extra:?}): {} sequence gaps in the recording",
                    r.gaps
                );
            }
            if first {
                with.push(r)
            } else {
                without.push(r)
            }
        }
    }
    Ok((with, without))
}

pub fn print_foxglove_ab(with: &[RunRecord], without: &[RunRecord]) {
    print_ab(("with Foxglove channels", with), ("--no-foxglove", without));
}

/// Both sides of an A/B comparison and the ratio of their median real-time factors.
pub fn print_ab((a_name, with): (&str, &[RunRecord]), (b_name, without): (&str, &[RunRecord])) {
    let line = |name: &str, rs: &[RunRecord]| {
        let rtf = Spread::of(&rs.iter().map(RunRecord::rtf).collect::<Vec<_>>());
        let wait = Spread::of(
            &rs.iter()
                .map(|r| r.stats.wait_ns as f64 / r.stats.frames.max(1) as f64 / 1e3)
                .collect::<Vec<_>>(),
        );
        let mb = Spread::of(
            &rs.iter()
                .map(|r| r.file_bytes as f64 / 1e6)
                .collect::<Vec<_>>(),
        );
        println!(
            "  {name:<26} real-time factor median {:.1}x (min {:.1}x, max {:.1}x, {} runs); sim lockstep wait {:.1} µs/frame; MCAP {:.1} MB",
            rtf.median, rtf.min, rtf.max, rtf.n, wait.median, mb.median
        );
        rtf.median
    };
    println!("default scenario, whole group + recording, alternating runs:");
    let a = line(a_name, with);
    let b = line(b_name, without);
    println!("  ratio of medians ({a_name} / {b_name}): {:.3}", a / b);
}

/// Camera configurations of the recorder benchmark, in growing data rate.
const RECORDER_CONFIGS: [(u32, u32, f64); 4] = [
    (160, 120, 30.0),
    (424, 240, 30.0),
    (640, 480, 30.0),
    (640, 480, 90.0),
];

pub fn run_recorder(a: &RecorderArgs) -> Result<()> {
    let configs = if a.quick {
        &RECORDER_CONFIGS[..1]
    } else {
        &RECORDER_CONFIGS[..]
    };
    print_recorder(&recorder(configs)?);
    Ok(())
}

/// `rtf`: repeated runs of the default scenario.
pub fn rtf(runs: usize) -> Result<Vec<RunRecord>> {
    let scratch = Scratch::new("rtf")?;
    let scenario = default_scenario()?;
    let mut out = Vec::new();
    for i in 0..runs {
        let record = scratch.0.join(format!("rtf-{i}.mcap"));
        let run = format!("bench-rtf-{}-{i}", std::process::id());
        let r = run_once(&scenario, &run, &record)?;
        if r.gaps != 0 {
            bail!("run {i}: {} sequence gaps in the recording", r.gaps);
        }
        out.push(r);
    }
    Ok(out)
}

/// Summary line of the rtf runs.
pub fn print_rtf(records: &[RunRecord]) {
    let rtf: Vec<f64> = records.iter().map(RunRecord::rtf).collect();
    let per_frame = |f: fn(&RunStats) -> u64| -> Vec<f64> {
        records
            .iter()
            .map(|r| f(&r.stats) as f64 / r.stats.frames.max(1) as f64 / 1e3)
            .collect()
    };
    let s = Spread::of(&rtf);
    println!(
        "default scenario, whole group + recording: real-time factor median {:.1}x (min {:.1}x, max {:.1}x, {} runs)",
        s.median, s.min, s.max, s.n
    );
    for (name, v) in [
        ("physics", per_frame(|s| s.physics_ns)),
        ("camera", per_frame(|s| s.camera_ns)),
        ("publish", per_frame(|s| s.publish_ns)),
        ("lockstep wait", per_frame(|s| s.wait_ns)),
    ] {
        let s = Spread::of(&v);
        println!(
            "  per frame {name}: median {:.1} µs (min {:.1}, max {:.1})",
            s.median, s.min, s.max
        );
    }
    let p50: Vec<f64> = records
        .iter()
        .map(|r| r.stats.sync_p50_ns as f64 / 1e3)
        .collect();
    let p99: Vec<f64> = records
        .iter()
        .map(|r| r.stats.sync_p99_ns as f64 / 1e3)
        .collect();
    println!(
        "  control-frame round trip: p50 median {:.0} µs, p99 median {:.0} µs",
        Spread::of(&p50).median,
        Spread::of(&p99).median
    );
}

/// One recorder configuration's result.
#[derive(Debug, Clone)]
pub struct RecorderPoint {
    pub label: String,
    pub record: RunRecord,
    pub cloud_mb_s_sim: f64,
}

/// `recorder`: growing camera data rates; every run checked for drops.
pub fn recorder(configs: &[(u32, u32, f64)]) -> Result<Vec<RecorderPoint>> {
    let scratch = Scratch::new("recorder")?;
    let mut out = Vec::new();
    for (i, &(w, h, hz)) in configs.iter().enumerate() {
        let scenario = camera_variant(&scratch.0, w, h, hz)?;
        let sc = Scenario::from_file(&scenario)?;
        let record = scratch.0.join(format!("rec-{i}.mcap"));
        let run = format!("bench-rec-{}-{i}", std::process::id());
        let r = run_once(&scenario, &run, &record)?;
        if r.gaps != 0 {
            bail!(
                "{w}x{h} at {hz} Hz: {} sequence gaps: the recorder dropped data",
                r.gaps
            );
        }
        // Exactly what the schedule published: one state per state period, one cloud
        // per camera period, over the frames run.
        let frames = r.stats.frames;
        let state_period = sc.period_frames(sc.rates.state_hz);
        let cam_period = sc.period_frames(hz);
        for (topic, period) in [("/v0/state", state_period), ("/v0/cloud", cam_period)] {
            let want = frames.div_ceil(period);
            let got = r.messages.get(topic).copied().unwrap_or(0);
            if got != want {
                bail!(
                    "{w}x{h} at {hz} Hz: {topic} has {got} messages, the schedule published {want}"
                );
            }
        }
        let points = u64::from(w) * u64::from(h);
        out.push(RecorderPoint {
            label: format!("{w}x{h} @ {hz:.0} Hz"),
            cloud_mb_s_sim: points as f64 * 12.0 * hz / 1e6,
            record: r,
        });
    }
    Ok(out)
}

pub fn print_recorder(points: &[RecorderPoint]) {
    println!(
        "{:<18} {:>12} {:>10} {:>12} {:>10} {:>8} {:>6} {:>9} {:>9}",
        "camera",
        "cloud MB/s*",
        "RTF",
        "ingest MB/s",
        "MCAP MB",
        "ratio",
        "gaps",
        "ray-cast",
        "waiting"
    );
    for p in points {
        let r = &p.record;
        let share = |ns: u64| 100.0 * ns as f64 / r.stats.wall_ns.max(1) as f64;
        println!(
            "{:<18} {:>12.1} {:>9.1}x {:>12.1} {:>10.1} {:>7.1}x {:>6} {:>8.0}% {:>8.0}%",
            p.label,
            p.cloud_mb_s_sim,
            r.rtf(),
            r.ingest_mb_s(),
            r.file_bytes as f64 / 1e6,
            r.total_bytes() as f64 / r.file_bytes.max(1) as f64,
            r.gaps,
            share(r.stats.camera_ns),
            share(r.stats.wait_ns),
        );
    }
    println!("  * bounded cloud payload per simulated second (the upper bound; the camera returns fewer points where rays miss)");
    println!("  ray-cast / waiting: share of the sim's wall time spent ray casting / blocked on the other processes (sensing, planning, control, the recorder's acknowledgements)");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_median_and_spread() {
        let s = Spread::of(&[3.0, 1.0, 2.0, f64::NAN]);
        assert_eq!((s.n, s.median, s.min, s.max), (3, 2.0, 1.0, 3.0));
        assert_eq!(Spread::of(&[1.0, 2.0, 3.0, 4.0]).median, 2.5);
        assert!(Spread::of(&[]).median.is_nan());
    }

    #[test]
    fn camera_variants_change_only_the_camera() {
        let dir = Scratch::new("variant-test").expect("scratch");
        let p = camera_variant(&dir.0, 424, 240, 60.0).expect("variant");
        let s = Scenario::from_file(&p).expect("valid");
        let d = Scenario::from_file(default_scenario().expect("default")).expect("default");
        assert_eq!(
            (s.vehicles[0].camera.width, s.vehicles[0].camera.height),
            (424, 240)
        );
        assert_eq!(s.vehicles[0].camera.rate_hz, 60.0);
        assert_eq!(s.world, d.world);
        assert_eq!(s.strategy, d.strategy);
    }
}
