//! `aviary report`: figures drawn from a recording alone. The SVGs parse, each series
//! has one point per recorded message, threshold lines sit where their values say, the
//! PNGs have the asked size and are not blank, the index page loads every figure in
//! headless Chromium, and a bad recording exits 2 with a clear message. A swarm
//! recording gets the four chapter-8 figures instead of the per-vehicle ones
//! ([`check_swarm_report`], run on the ch8 n = 4 recording of `flocking.rs`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use aviary_interfaces::msgs::{event_kind, Event, Perception, State, TrajectoryReference};

use crate::support::{aviary, repo_root, run, shipped_scenario, Recording, Scratch};

pub use swarm::check_swarm_report;

const SIZE: (u32, u32) = (1000, 700);

/// The figures a single-vehicle ch5 run has, in page order.
const SINGLE: [&str; 5] = ["paths", "distance", "speed", "modes", "tracking"];

/// The figures a swarm run (thesis ch8) has, in page order.
pub const SWARM: [&str; 4] = ["swarm_paths", "separation", "formation", "goal_region"];

/// `aviary report REC --out DIR --size 1000x700`, which must succeed.
fn report(scratch: &Scratch, rec: &Path, out: &Path) {
    let size = format!("{}x{}", SIZE.0, SIZE.1);
    let o = aviary(
        &[
            "report".as_ref(),
            rec.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--size".as_ref(),
            size.as_ref(),
        ],
        scratch,
    );
    assert_eq!(
        o.code(),
        Some(0),
        "aviary report failed\n{}",
        o.transcript()
    );
}

/// One SVG element of a series: its tag name and points [px].
type Element = (String, Vec<(f64, f64)>);

/// Elements of an SVG tagged `data-series`, by id: their tag names and point lists.
struct Svg {
    width: String,
    height: String,
    series: BTreeMap<String, Vec<Element>>,
}

fn parse_points(s: &str) -> Vec<(f64, f64)> {
    s.split_whitespace()
        .map(|p| {
            let (x, y) = p
                .split_once(',')
                .unwrap_or_else(|| panic!("bad point `{p}`"));
            (x.parse().expect("x"), y.parse().expect("y"))
        })
        .collect()
}

fn read_svg(path: &Path) -> Svg {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{} is not well-formed XML: {e}", path.display()));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg", "{}", path.display());
    let mut series: BTreeMap<String, Vec<Element>> = BTreeMap::new();
    for n in doc.descendants().filter(|n| n.is_element()) {
        let Some(id) = n.attribute("data-series") else {
            continue;
        };
        let pts = match n.tag_name().name() {
            "polyline" | "polygon" => parse_points(n.attribute("points").unwrap_or("")),
            "circle" => vec![(
                n.attribute("cx").and_then(|v| v.parse().ok()).expect("cx"),
                n.attribute("cy").and_then(|v| v.parse().ok()).expect("cy"),
            )],
            "line" => {
                let a = |k: &str| n.attribute(k).and_then(|v| v.parse().ok()).expect(k);
                vec![(a("x1"), a("y1")), (a("x2"), a("y2"))]
            }
            _ => Vec::new(),
        };
        series
            .entry(id.to_string())
            .or_default()
            .push((n.tag_name().name().to_string(), pts));
    }
    Svg {
        width: root.attribute("width").unwrap_or("").to_string(),
        height: root.attribute("height").unwrap_or("").to_string(),
        series,
    }
}

impl Svg {
    /// Elements of series `id` (panics naming the ids present if there is none).
    fn get(&self, id: &str) -> &[Element] {
        self.series.get(id).unwrap_or_else(|| {
            panic!(
                "no series `{id}`; present: {:?}",
                self.series.keys().collect::<Vec<_>>()
            )
        })
    }

    /// Points of a polyline series over all its segments.
    fn line_points(&self, id: &str) -> usize {
        self.get(id)
            .iter()
            .filter(|(tag, _)| tag == "polyline")
            .map(|(_, p)| p.len())
            .sum()
    }

    /// Number of elements of tag `tag` in series `id` (0 if absent).
    fn count(&self, id: &str, tag: &str) -> usize {
        self.series
            .get(id)
            .map_or(0, |els| els.iter().filter(|(t, _)| t == tag).count())
    }

    /// Pixel y of a horizontal line series (every element of it at one y).
    fn hline_y(&self, id: &str) -> f64 {
        let ys: Vec<f64> = self
            .get(id)
            .iter()
            .flat_map(|(_, p)| p.iter().map(|q| q.1))
            .collect();
        assert!(!ys.is_empty(), "{id}: no points");
        assert!(
            ys.iter().all(|y| *y == ys[0]),
            "{id} is not horizontal: {ys:?}"
        );
        ys[0]
    }
}

/// Checks a PNG's size and that it is a drawing: many colours, much non-white ink.
fn check_png(path: &Path) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut dec = png::Decoder::new(std::io::BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut reader = dec
        .read_info()
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG frame");
    assert_eq!((info.width, info.height), SIZE, "{}: size", path.display());
    let channels = info.color_type.samples();
    assert!(channels >= 3, "{}: {:?}", path.display(), info.color_type);
    let px: Vec<&[u8]> = buf[..info.buffer_size()].chunks(channels).collect();
    let colours: std::collections::BTreeSet<[u8; 3]> =
        px.iter().map(|p| [p[0], p[1], p[2]]).collect();
    let ink = px.iter().filter(|p| p[..3] != [255, 255, 255]).count();
    assert!(
        colours.len() > 20,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
    assert!(
        ink * 100 > px.len(),
        "{}: only {ink} of {} pixels are not background",
        path.display(),
        px.len()
    );
}

/// Stamps [s] of a recorded topic's messages.
fn stamps<T: aviary_interfaces::zero_copy::PlainOldDataWithoutPadding + HasStamp>(
    rec: &Recording,
    topic: &str,
) -> Vec<u64> {
    rec.decode::<T>(topic).iter().map(|m| m.stamp()).collect()
}

trait HasStamp {
    fn stamp(&self) -> u64;
}
impl HasStamp for State {
    fn stamp(&self) -> u64 {
        self.header.stamp_ns
    }
}
impl HasStamp for TrajectoryReference {
    fn stamp(&self) -> u64 {
        self.header.stamp_ns
    }
}

/// `node tests/node/check_report.mjs INDEX SHOT FIGURES…`; missing Node packages or
/// Chromium fail with how to install them.
fn check_in_browser(index: &Path, shot: &Path, figures: &[&str]) {
    let node_dir = repo_root().join("tests/node");
    let chromium = std::env::var_os("AVIARY_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    assert!(
        chromium.is_file(),
        "{} is missing: install Chromium (Debian: `apt-get install -y chromium`; \
         scripts/test.sh does it) or set AVIARY_CHROMIUM",
        chromium.display()
    );
    assert!(
        node_dir.join("node_modules/playwright-core").is_dir(),
        "tests/node/node_modules is missing: run `npm ci --prefix tests/node` \
         (scripts/test.sh does it)"
    );
    let out = Command::new("node")
        .arg(node_dir.join("check_report.mjs"))
        .arg(index)
        .arg(shot)
        .args(figures)
        .output()
        .unwrap_or_else(|e| panic!("running node (install Node.js ≥ 20): {e}"));
    let log = format!(
        "--- stdout ---\n{}--- stderr ---\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "check_report.mjs failed ({})\n{log}",
        out.status
    );
    let shot_len = std::fs::metadata(shot).map(|m| m.len()).unwrap_or(0);
    assert!(
        shot_len > 10_000,
        "screenshot {} is {shot_len} bytes\n{log}",
        shot.display()
    );
}

#[test]
fn the_report_draws_every_recorded_series_and_the_page_loads_them() {
    let scratch = Scratch::new("report");
    let o = run(&shipped_scenario("default.toml"), &scratch);
    assert_eq!(o.code(), Some(0), "{}", o.transcript());
    let out = scratch.dir.join("report");
    report(&scratch, &scratch.record, &out);

    let rec = Recording::read(&scratch.record);
    let states = rec.count("/v0/state");
    assert!(states > 1000, "{states} states");
    let switches = rec
        .decode::<Event>("/v0/events")
        .iter()
        .filter(|e| e.kind == event_kind::MODE_SWITCH)
        .count();
    assert!(
        switches >= 2,
        "the default run switches into avoidance and back"
    );
    let seen = rec
        .decode::<Perception>("/v0/perception")
        .iter()
        .filter(|p| p.obstacle_seen != 0 && p.distance.is_finite())
        .count();

    for name in SINGLE {
        check_png(&out.join(format!("{name}.png")));
    }
    assert!(
        !out.join("fleet.svg").exists(),
        "one vehicle: no fleet figure"
    );

    let paths = read_svg(&out.join("paths.svg"));
    assert_eq!(
        (paths.width.as_str(), paths.height.as_str()),
        ("1000", "700"),
        "SVG size"
    );
    for view in ["xy", "xz", "yz"] {
        assert_eq!(
            paths.line_points(&format!("{view}/v0/path")),
            states,
            "{view} path: one point per /v0/state message"
        );
        assert_eq!(
            paths.count(&format!("{view}/v0/switch"), "polygon"),
            switches,
            "{view}: one triangle per MODE_SWITCH event"
        );
        assert_eq!(
            paths.count(&format!("{view}/obstacle/0"), "polygon"),
            1,
            "{view}: the sphere"
        );
        assert_eq!(paths.count(&format!("{view}/v0/start"), "circle"), 1);
    }
    // The sphere (radius 0.5) is a circle in every view: as wide as it is tall (equal
    // axes), in pixels.
    for view in ["xy", "xz", "yz"] {
        let pts = &paths.get(&format!("{view}/obstacle/0"))[0].1;
        let (x0, x1) = pts
            .iter()
            .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.0), a.1.max(p.0)));
        let (y0, y1) = pts
            .iter()
            .fold((f64::MAX, f64::MIN), |a, p| (a.0.min(p.1), a.1.max(p.1)));
        let (w, h) = (x1 - x0, y1 - y0);
        assert!(
            w > 10.0 && (w - h).abs() <= 0.1 * w + 2.0,
            "{view}: sphere is {w} × {h} px"
        );
    }

    let distance = read_svg(&out.join("distance.svg"));
    assert_eq!(
        distance.line_points("v0/clearance"),
        states,
        "true clearance per state"
    );
    assert_eq!(
        distance.line_points("v0/sensed"),
        seen,
        "sensed d per perception with an obstacle"
    );
    // Pixel y grows downwards: d_safe (0.35) < d0 (0.5) < C (0.75).
    let (safe, d0, c) = (
        distance.hline_y("v0/d_safe"),
        distance.hline_y("v0/d0"),
        distance.hline_y("v0/C"),
    );
    assert!(
        safe > d0 && d0 > c,
        "threshold lines out of order: d_safe {safe}, d0 {d0}, C {c}"
    );

    let speed = read_svg(&out.join("speed.svg"));
    assert_eq!(speed.line_points("v0/speed"), states);
    assert_eq!(speed.line_points("v0/omega"), states);
    speed.hline_y("v_bar");
    speed.hline_y("rate_bound");

    let modes = read_svg(&out.join("modes.svg"));
    assert_eq!(modes.count("v0/switch", "polygon"), switches);
    assert!(modes.line_points("v0/reference_mode") >= 2 * switches);

    let refs = stamps::<TrajectoryReference>(&rec, "/v0/reference");
    let with_ref = stamps::<State>(&rec, "/v0/state")
        .iter()
        .filter(|t| refs.first().is_some_and(|r| r <= *t))
        .count();
    let tracking = read_svg(&out.join("tracking.svg"));
    assert_eq!(tracking.line_points("v0/tracking_error"), with_ref);

    let index = std::fs::read_to_string(out.join("index.html")).expect("index.html");
    for name in SINGLE {
        assert!(
            index.contains(&format!("src=\"{name}.svg\"")),
            "index.html lacks {name}.svg"
        );
    }
    assert!(
        index.contains("id=\"verdict\">PASS"),
        "the default run passes its criteria"
    );
    assert!(
        !index.contains("http://") && !index.contains("https://"),
        "external reference"
    );
    check_in_browser(
        &out.join("index.html"),
        &scratch.dir.join("report.png"),
        &SINGLE,
    );
}

#[test]
fn a_two_vehicle_report_has_the_fleet_figure() {
    let scratch = Scratch::new("report-fleet");
    let o = run(&shipped_scenario("two_vehicles.toml"), &scratch);
    assert!(o.code().is_some(), "{}", o.transcript());
    let out = scratch.dir.join("report");
    report(&scratch, &scratch.record, &out);
    let rec = Recording::read(&scratch.record);
    let t0 = stamps::<State>(&rec, "/v0/state");
    let t1: std::collections::BTreeSet<u64> =
        stamps::<State>(&rec, "/v1/state").into_iter().collect();
    let common = t0.iter().filter(|t| t1.contains(t)).count();
    assert!(common > 100);
    let fleet = read_svg(&out.join("fleet.svg"));
    assert_eq!(fleet.line_points("fleet/min_separation"), common);
    assert_eq!(fleet.line_points("fleet/max_separation"), common);
    for v in 0..2 {
        assert_eq!(
            fleet.line_points(&format!("v{v}/goal_distance")),
            rec.count(&format!("/v{v}/state"))
        );
    }
    let paths = read_svg(&out.join("paths.svg"));
    assert_eq!(paths.line_points("xy/v1/path"), rec.count("/v1/state"));
    check_png(&out.join("fleet.png"));
}

#[test]
fn a_damaged_foreign_or_missing_recording_exits_2_and_a_truncated_one_is_drawn_with_a_warning() {
    let scratch = Scratch::new("report-bad");
    let o = run(&shipped_scenario("default.toml"), &scratch);
    assert_eq!(o.code(), Some(0), "{}", o.transcript());
    let bytes = std::fs::read(&scratch.record).expect("recording");

    // A file cut in half (a killed recorder's): drawn from what is readable, with a
    // warning (issue 12, defect 8).
    let truncated = scratch.dir.join("truncated.mcap");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).expect("write");
    let out = scratch.dir.join("out-truncated");
    let o = aviary(
        &[
            "report".as_ref(),
            truncated.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ],
        &scratch,
    );
    let t = o.transcript();
    assert_eq!(o.code(), Some(0), "{t}");
    assert!(
        o.stderr.contains("is incomplete") && o.stderr.contains("aviary recover"),
        "{t}"
    );
    assert!(out.join("index.html").exists(), "{t}");

    // A finished file with bytes overwritten in the middle of a chunk.
    let damaged = scratch.dir.join("damaged.mcap");
    let mut broken = bytes.clone();
    let mid = broken.len() / 2;
    broken[mid..mid + 256].fill(0xa5);
    std::fs::write(&damaged, &broken).expect("write");
    let foreign = scratch.dir.join("foreign.mcap");
    write_foreign_mcap(&foreign);
    let garbage = scratch.dir.join("garbage.mcap");
    std::fs::write(&garbage, b"not an mcap file at all\n").expect("write");
    let missing = scratch.dir.join("missing.mcap");

    for (file, says) in [
        (&damaged, "truncated or damaged"),
        (&foreign, "not an Aviary recording"),
        (&garbage, "not a readable MCAP file"),
        (&missing, "No such file"),
    ] {
        let out = scratch.dir.join("out");
        let o = aviary(
            &[
                "report".as_ref(),
                file.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
            ],
            &scratch,
        );
        let t = o.transcript();
        assert_eq!(
            o.code(),
            Some(2),
            "{}: bad input exits 2\n{t}",
            file.display()
        );
        assert!(
            o.stderr.contains(says),
            "{}: expected `{says}`\n{t}",
            file.display()
        );
        assert!(!o.stderr.contains("panicked"), "{t}");
        assert!(
            !out.join("index.html").exists(),
            "no report from a bad recording"
        );
    }
}

/// An MCAP file of someone else's: a channel and messages, no `aviary.run` metadata.
fn write_foreign_mcap(path: &Path) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).expect("create"));
    let mut w = mcap::Writer::new(file).expect("mcap writer");
    let ch = w
        .add_channel(0, "/chatter", "json", &BTreeMap::new())
        .expect("channel");
    for k in 0..10u64 {
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch,
                sequence: k as u32,
                log_time: k * 1_000_000,
                publish_time: k * 1_000_000,
            },
            br#"{"data":"hello"}"#,
        )
        .expect("message");
    }
    w.finish().expect("finish");
}

/// The report of a swarm recording. Its test lives with the run that makes the
/// recording (`flocking::four_agents_flock_around_the_obstacle_into_the_goal_region`,
/// thesis ch8 n = 4), so no second swarm run is needed.
mod swarm {
    use std::path::Path;

    use super::{check_png, read_svg, report, SINGLE, SWARM};
    use crate::support::Scratch;

    /// `aviary report` on the swarm recording `rec` of `frames` `swarm/state` frames
    /// and `agents` agents (at most 7, so each has its own goal-distance line; fewer
    /// frames than the paths figure keeps, so each path has one point per frame): the
    /// four swarm figures and no per-vehicle one, index.html shows them in order with
    /// the run's verdict, every series has one point per frame, and the threshold lines
    /// sit in the order of their values.
    pub fn check_swarm_report(scratch: &Scratch, rec: &Path, frames: usize, agents: usize) {
        let out = scratch.dir.join("report");
        report(scratch, rec, &out);
        for name in SWARM {
            check_png(&out.join(format!("{name}.png")));
            assert!(out.join(format!("{name}.svg")).is_file(), "{name}.svg");
        }
        for name in SINGLE.iter().chain(&["fleet"]) {
            assert!(
                !out.join(format!("{name}.svg")).exists(),
                "a swarm run has no per-vehicle `{name}` figure"
            );
        }

        let index = std::fs::read_to_string(out.join("index.html")).expect("index.html");
        let mut at = 0;
        for name in SWARM {
            let pos = index
                .find(&format!(
                    "<figure id=\"fig-{name}\"><img class=\"figure\" src=\"{name}.svg\""
                ))
                .unwrap_or_else(|| panic!("index.html does not show {name}.svg"));
            assert!(pos > at, "index.html: {name} out of order");
            at = pos;
        }
        assert!(
            index.contains("id=\"verdict\">PASS"),
            "the n = 4 run passes its criteria, the swarm ones too"
        );
        assert!(
            index.contains("<table id=\"swarm\">"),
            "the swarm outcome table"
        );

        let paths = read_svg(&out.join("swarm_paths.svg"));
        for view in ["3d", "xy", "xz", "yz"] {
            for i in 0..agents {
                assert_eq!(
                    paths.line_points(&format!("{view}/a{i}/path")),
                    frames,
                    "{view}: agent {i}'s path, one point per swarm/state frame"
                );
            }
            assert_eq!(paths.count(&format!("{view}/start"), "circle"), agents);
            assert!(
                paths.line_points(&format!("{view}/goal")) > 50,
                "{view}: G's outline"
            );
            assert_eq!(
                paths.count(&format!("{view}/obstacle/0"), "polygon"),
                1,
                "{view}: the sphere"
            );
        }

        let separation = read_svg(&out.join("separation.svg"));
        assert_eq!(separation.line_points("swarm/min_distance"), frames);
        // Pixel y grows downwards: d_s (1 m) below d_ij (5 m).
        assert!(separation.hline_y("swarm/d_s") > separation.hline_y("swarm/d_ij"));

        let formation = read_svg(&out.join("formation.svg"));
        // r_c = 20 m: some pair is always in range (agents start in a 20 m box).
        assert_eq!(formation.line_points("swarm/formation_max"), frames);
        assert_eq!(formation.line_points("swarm/formation_mean"), frames);
        formation.hline_y("swarm/formation_tolerance");

        let goal = read_svg(&out.join("goal_region.svg"));
        for i in 0..agents {
            assert_eq!(goal.line_points(&format!("a{i}/goal_distance")), frames);
        }
        goal.hline_y("swarm/goal_boundary");
    }
}
