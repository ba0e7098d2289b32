//! Unit tests of the swarm figures (thesis ch8) on synthetic runs: the per-frame
//! scalars against brute force, the threshold lines where the scenario puts them, the
//! bounded path sampling, and which figures apply to which runs.

use std::collections::BTreeMap;

use aviary_consensus::swarm_metrics::frame_metrics;
use aviary_consensus::Neighbours;
use aviary_interfaces::msgs::AgentState;
use aviary_interfaces::scenario::Scenario;

use super::data::{RunData, Thresholds, VehicleData};
use super::plot::{Panel, Plot};
use super::swarm_data::{
    min_median_max, neighbour_errors, SwarmPass, FEW_AGENTS, PATH_BUDGET, PATH_MIN,
};
use super::{formation, goal_region, render, separation, swarm_paths, Figure, FIGURES};
use crate::summary::RunSummary;

const N4: &str = include_str!("../../../../sim/scenarios/ch8_n4_obstacle.toml");
const N20: &str = include_str!("../../../../sim/scenarios/ch8_n20.toml");
const N1000: &str = include_str!("../../../../sim/scenarios/ch8_n1000.toml");
const DEFAULT: &str = include_str!("../../../../sim/scenarios/default.toml");

/// Deterministic uniform numbers in [0, 1) (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` agents uniformly in the cube `[c − h, c + h]³`.
fn frame(rng: &mut Rng, n: usize, c: f64, h: f64) -> Vec<AgentState> {
    (0..n)
        .map(|i| AgentState {
            vehicle: i as u32,
            position: [0, 1, 2].map(|_| c + h * (2.0 * rng.next() - 1.0)),
            ..Default::default()
        })
        .collect()
}

fn scenario(toml: &str) -> Scenario {
    Scenario::from_toml_str(toml, "test scenario").expect("the scenario loads")
}

/// A run of `scenario` whose recording held `frames` (frame k at t = k / 10 s).
fn swarm_run(scenario: Scenario, frames: impl IntoIterator<Item = Vec<AgentState>>) -> RunData {
    let mut pass = SwarmPass::new(&scenario).expect("a swarm scenario");
    let mut end_s = 0.0;
    for (k, states) in frames.into_iter().enumerate() {
        end_s = k as f64 * 0.1;
        pass.frame(end_s, &states);
    }
    let (swarm, summary) = pass.finish();
    run_data(scenario, Some(swarm), summary, end_s)
}

fn run_data(
    scenario: Scenario,
    swarm: Option<super::swarm_data::SwarmData>,
    swarm_summary: Option<crate::summary::SwarmSummary>,
    end_s: f64,
) -> RunData {
    RunData {
        meta: BTreeMap::new(),
        thresholds: Thresholds::of(&scenario),
        vehicles: scenario
            .vehicles
            .iter()
            .map(|v| VehicleData {
                name: v.name.clone(),
                start: v.start,
                goal: v.goal,
                ..VehicleData::default()
            })
            .collect(),
        swarm,
        summary: RunSummary {
            vehicles: Vec::new(),
            swarm: swarm_summary,
            channel_counts: BTreeMap::new(),
            stats: None,
            consensus: BTreeMap::new(),
            recorder: None,
            faults: Vec::new(),
        },
        end_s,
        scenario,
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt()
}

fn brute_min(s: &[AgentState]) -> f64 {
    let mut m = f64::INFINITY;
    for i in 0..s.len() {
        for j in i + 1..s.len() {
            m = m.min(dist(s[i].position, s[j].position));
        }
    }
    m
}

/// Every `(i, j ∈ N_i)` error by brute force: the agents within `r_c` sorted by
/// (distance, index), all or the `k` nearest (agents sharing a position included, at
/// distance 0).
fn brute_errors(s: &[AgentState], r_c: f64, d_ij: f64, nb: Neighbours) -> Vec<f64> {
    let mut out = Vec::new();
    for (i, a) in s.iter().enumerate() {
        let mut within: Vec<(f64, usize)> = s
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(j, b)| (dist(a.position, b.position), j))
            .filter(|(d, _)| *d <= r_c)
            .collect();
        within.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let k = match nb {
            Neighbours::Nearest(k) => (k as usize).min(within.len()),
            _ => within.len(),
        };
        out.extend(within[..k].iter().map(|(d, _)| (d - d_ij).abs()));
    }
    out
}

fn panel<'a>(plot: &'a Plot, title_starts: &str) -> &'a Panel {
    plot.panels
        .iter()
        .find(|p| p.title.starts_with(title_starts))
        .unwrap_or_else(|| panic!("no panel `{title_starts}…`"))
}

fn line<'a>(p: &'a Panel, id: &str) -> &'a [(f64, f64)] {
    &p.lines
        .iter()
        .find(|l| l.id == id)
        .unwrap_or_else(|| panic!("no line `{id}` in `{}`", p.title))
        .points
}

fn hline(p: &Panel, id: &str) -> Option<f64> {
    p.hlines.iter().find(|h| h.id == id).map(|h| h.y)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(1.0)
}

#[test]
fn swarm_figures_apply_to_swarm_runs_only_and_the_others_step_aside() {
    let swarm_names = ["swarm_paths", "separation", "formation", "goal_region"];
    let mut names: Vec<&str> = FIGURES.iter().map(|f| f.name()).collect();
    for s in swarm_names {
        assert!(names.contains(&s), "{s} is not in FIGURES");
    }
    // The captions name the number of agents drawn one by one.
    assert_eq!(FEW_AGENTS, 7);
    for f in [
        &goal_region::GoalRegion as &dyn Figure,
        &swarm_paths::SwarmPaths,
    ] {
        assert!(f.caption().contains(" 7 agents"), "{}", f.name());
    }
    names.sort_unstable();
    names.dedup();
    assert_eq!(
        names.len(),
        FIGURES.len(),
        "figure names are file stems: unique"
    );

    let mut rng = Rng(7);
    let swarm = swarm_run(
        scenario(N4),
        (0..20).map(|_| frame(&mut rng, 4, 10.0, 10.0)),
    );
    assert!(swarm.is_swarm());
    let plain = run_data(scenario(DEFAULT), None, None, 10.0);
    assert!(!plain.is_swarm());
    for f in FIGURES {
        let is_swarm_figure = swarm_names.contains(&f.name());
        assert_eq!(
            f.build(&swarm).is_some(),
            is_swarm_figure,
            "{} on a swarm run",
            f.name()
        );
        if is_swarm_figure {
            assert!(f.build(&plain).is_none(), "{} on a ch5 run", f.name());
        }
    }
}

#[test]
fn the_min_distance_series_is_the_brute_force_minimum_against_d_s() {
    let mut rng = Rng(11);
    for (toml, n) in [(N4, 4), (N20, 20)] {
        let frames: Vec<Vec<AgentState>> =
            (0..50).map(|_| frame(&mut rng, n, 30.0, 12.0)).collect();
        let run = swarm_run(scenario(toml), frames.clone());
        let w = run.swarm.as_ref().expect("swarm data");
        assert_eq!(w.frames.len(), frames.len());
        for (f, s) in w.frames.iter().zip(&frames) {
            assert!(
                close(f.min_distance, brute_min(s)),
                "{} vs {}",
                f.min_distance,
                brute_min(s)
            );
        }
        let plot = separation::Separation.build(&run).expect("a swarm run");
        let p = panel(&plot, "Minimum inter-agent distance");
        let pts = line(p, "swarm/min_distance");
        assert_eq!(pts.len(), frames.len(), "one point per frame");
        for ((t, d), (k, s)) in pts.iter().zip(frames.iter().enumerate()) {
            assert!(close(*t, k as f64 * 0.1));
            assert!(close(*d, brute_min(s)));
        }
        // Both shipped scenarios: d_s = 1, d_ij = 5, and min_separation = d_s (one line).
        assert_eq!(hline(p, "swarm/d_s"), Some(1.0));
        assert_eq!(hline(p, "swarm/d_ij"), Some(5.0));
        assert_eq!(hline(p, "swarm/min_separation"), None);
        let lowest = frames
            .iter()
            .map(|s| brute_min(s))
            .fold(f64::INFINITY, f64::min);
        let m = p
            .markers
            .iter()
            .find(|m| m.id == "swarm/lowest")
            .expect("marker");
        assert!(close(m.points[0].1, lowest));
        // The run summary's minimum is the same.
        let sm = run.summary.swarm.as_ref().expect("summary");
        assert!(close(sm.min_distance, lowest));
    }
    // A criterion other than d_s gets its own line.
    let run = swarm_run(
        scenario(&N4.replace("min_separation = 1.0", "min_separation = 1.5")),
        (0..3).map(|_| frame(&mut rng, 4, 0.0, 10.0)),
    );
    let plot = separation::Separation.build(&run).expect("a swarm run");
    assert_eq!(hline(&plot.panels[0], "swarm/min_separation"), Some(1.5));
    assert_eq!(hline(&plot.panels[0], "swarm/d_s"), Some(1.0));
}

#[test]
fn the_formation_error_is_the_max_and_mean_over_the_laws_neighbour_pairs() {
    let mut rng = Rng(23);
    // ch8_n4: every agent within r_c = 20; ch8_n20: the two nearest within r_c = 12.
    for (toml, n, r_c, nb) in [
        (N4, 4, 20.0, Neighbours::All),
        (N20, 20, 12.0, Neighbours::Nearest(2)),
    ] {
        let frames: Vec<Vec<AgentState>> = (0..40)
            .map(|k| frame(&mut rng, n, 0.0, 4.0 + k as f64))
            .collect();
        let run = swarm_run(scenario(toml), frames.clone());
        let w = run.swarm.as_ref().expect("swarm data");
        let law = w.law.expect("the flocking law parses");
        assert_eq!((law.r_c, law.d_ij, law.neighbours), (r_c, 5.0, nb));
        let mut gaps = 0;
        for (f, s) in w.frames.iter().zip(&frames) {
            let e = brute_errors(s, r_c, 5.0, nb);
            assert_eq!(f.pairs, e.len());
            // The largest error is the one the run summary judges.
            let fm = frame_metrics(s, r_c, 5.0, nb).formation_error;
            assert_eq!(neighbour_errors(s, r_c, 5.0, nb).max, fm);
            if e.is_empty() {
                assert!(f.formation_max.is_nan() && f.formation_mean.is_nan());
                gaps += 1;
                continue;
            }
            let max = e.iter().copied().fold(0.0, f64::max);
            let mean = e.iter().sum::<f64>() / e.len() as f64;
            assert!(close(f.formation_max, max), "{} vs {max}", f.formation_max);
            assert!(close(f.formation_max, fm));
            assert!(
                close(f.formation_mean, mean),
                "{} vs {mean}",
                f.formation_mean
            );
            assert!(f.formation_mean <= f.formation_max);
        }
        assert!(gaps < frames.len(), "some frame has neighbours");
        let plot = formation::Formation.build(&run).expect("a swarm run");
        let whole = &plot.panels[0];
        assert!(
            whole.title.contains(&format!("r_c = {r_c} m")),
            "{}",
            whole.title
        );
        assert_eq!(line(whole, "swarm/formation_max").len(), frames.len());
        assert_eq!(line(whole, "swarm/formation_mean").len(), frames.len());
        let tolerance = run
            .scenario
            .success
            .swarm
            .as_ref()
            .map(|c| c.formation_tolerance);
        assert_eq!(hline(whole, "swarm/formation_tolerance"), tolerance);
        assert!(tolerance.is_some());
        // The bottom panel: the last settle_s.
        let tail = &plot.panels[1];
        let pts = line(tail, "tail/swarm/formation_max");
        let end = (frames.len() - 1) as f64 * 0.1;
        assert!(pts
            .iter()
            .all(|(t, _)| *t >= end - run.scenario.sim.settle_s));
        assert_eq!(hline(tail, "tail/swarm/formation_tolerance"), tolerance);
    }
    // No `[success.swarm]`: no tolerance line.
    let text = N4.split("[success.swarm]").next().expect("text");
    let run = swarm_run(scenario(text), (0..3).map(|_| frame(&mut rng, 4, 0.0, 5.0)));
    let plot = formation::Formation.build(&run).expect("a swarm run");
    assert!(plot.panels[0].hlines.is_empty());
}

#[test]
fn neighbour_errors_match_frame_metrics_with_ties_and_coincident_agents() {
    let mut rng = Rng(41);
    for nb in [
        Neighbours::All,
        Neighbours::Nearest(1),
        Neighbours::Nearest(2),
        Neighbours::Nearest(6),
    ] {
        for case in 0..30 {
            let mut s = frame(&mut rng, 60, 0.0, 10.0 + case as f64);
            // Coincident agents (more than kiddo's 32 per bucket at one spot) and a
            // lattice row with equal distances.
            for a in s.iter_mut().take(case + 1) {
                a.position = [1.0, 2.0, 3.0];
            }
            for (k, a) in s.iter_mut().skip(40).enumerate() {
                a.position = [5.0 * k as f64, -20.0, 0.0];
            }
            let e = neighbour_errors(&s, 12.0, 5.0, nb);
            let brute = brute_errors(&s, 12.0, 5.0, nb);
            assert_eq!(e.pairs, brute.len(), "{nb:?} case {case}");
            assert_eq!(
                e.max,
                frame_metrics(&s, 12.0, 5.0, nb).formation_error,
                "{nb:?} case {case}: brute max {}",
                brute.iter().copied().fold(0.0, f64::max)
            );
            let sum: f64 = brute.iter().sum();
            assert!(close(e.sum, sum), "{nb:?} case {case}: {} vs {sum}", e.sum);
        }
    }
}

#[test]
fn goal_distances_are_lines_for_a_few_agents_and_a_band_for_many() {
    let mut rng = Rng(5);
    // n = 4: one line per agent, each ‖q_i − q_G‖ − R_G (q_G = [50, 50, 80], R_G = 10).
    let frames: Vec<Vec<AgentState>> = (0..30).map(|_| frame(&mut rng, 4, 50.0, 30.0)).collect();
    let run = swarm_run(scenario(N4), frames.clone());
    let plot = goal_region::GoalRegion.build(&run).expect("a swarm run");
    let p = &plot.panels[0];
    assert_eq!(p.lines.len(), 4);
    assert!(p.shapes.is_empty());
    for i in 0..4 {
        let pts = line(p, &format!("a{i}/goal_distance"));
        for ((_, d), s) in pts.iter().zip(&frames) {
            assert!(close(*d, dist(s[i].position, [50.0, 50.0, 80.0]) - 10.0));
        }
    }
    assert_eq!(hline(p, "swarm/goal_boundary"), Some(0.0));
    let inside = &plot.panels[1];
    assert_eq!(hline(inside, "swarm/agents"), Some(4.0));

    // n = 20 (> FEW_AGENTS = 7, see the first test): the min / median / max band.
    let frames: Vec<Vec<AgentState>> = (0..30).map(|_| frame(&mut rng, 20, 50.0, 30.0)).collect();
    let run = swarm_run(scenario(N20), frames.clone());
    let w = run.swarm.as_ref().expect("swarm data");
    for (f, s) in w.frames.iter().zip(&frames) {
        let mut d: Vec<f64> = s
            .iter()
            .map(|a| dist(a.position, [50.0, 50.0, 80.0]) - 15.0)
            .collect();
        d.sort_by(f64::total_cmp);
        assert!(close(f.goal_min, d[0]) && close(f.goal_max, d[19]));
        assert!(close(f.goal_median, 0.5 * (d[9] + d[10])));
        assert_eq!(f.in_goal, d.iter().filter(|x| **x <= 0.0).count());
        assert!(
            f.goal_each.is_empty(),
            "no per-agent series for a large swarm"
        );
    }
    let plot = goal_region::GoalRegion.build(&run).expect("a swarm run");
    let p = &plot.panels[0];
    assert!(
        p.lines.iter().all(|l| l.id.starts_with("swarm/")),
        "no per-agent lines"
    );
    let band = p
        .shapes
        .iter()
        .find(|s| s.id == "swarm/goal_band")
        .expect("band");
    assert_eq!(band.outline.len(), 2 * frames.len());
    let (lo, mid, hi) = (
        line(p, "swarm/goal_min"),
        line(p, "swarm/goal_median"),
        line(p, "swarm/goal_max"),
    );
    for k in 0..frames.len() {
        assert!(lo[k].1 <= mid[k].1 && mid[k].1 <= hi[k].1);
    }
    let count = line(&plot.panels[1], "swarm/in_goal");
    assert!(count.iter().all(|(_, c)| (0.0..=20.0).contains(c)));
}

#[test]
fn the_median_of_odd_even_and_empty_lists() {
    assert_eq!(min_median_max(&mut [3.0, 1.0, 2.0]), (1.0, 2.0, 3.0));
    assert_eq!(min_median_max(&mut [4.0, 1.0, 3.0, 2.0]), (1.0, 2.5, 4.0));
    let (a, b, c) = min_median_max(&mut []);
    assert!(a.is_nan() && b.is_nan() && c.is_nan());
}

#[test]
fn a_thousand_agent_run_keeps_bounded_path_samples_with_both_ends() {
    let sc = scenario(N1000);
    assert_eq!(sc.vehicles.len(), 1000);
    let cap = (PATH_BUDGET / 1000).max(PATH_MIN);
    let mut rng = Rng(3);
    let frames = 250;
    // Spread out (few neighbours within r_c), each frame drifting by +0.1 m in x.
    let base = frame(&mut rng, 1000, 100.0, 100.0);
    let run = swarm_run(
        sc,
        (0..frames).map(|k| {
            let mut s = base.clone();
            for a in &mut s {
                a.position[0] += 0.1 * k as f64;
            }
            s
        }),
    );
    let w = run.swarm.as_ref().expect("swarm data");
    assert_eq!(w.frames.len(), frames);
    assert!(
        w.path.len() <= cap + 1,
        "{} kept frames, cap {cap}",
        w.path.len()
    );
    assert!(w.path.len() >= cap / 2, "{} kept frames", w.path.len());
    assert!(w.path_stride.is_power_of_two() && w.path_stride > 1);
    assert_eq!(w.path.first().map(|f| f.index), Some(0));
    assert_eq!(w.path.last().map(|f| f.index), Some(frames as u64 - 1));
    let interior = &w.path[..w.path.len() - 1];
    assert!(interior
        .iter()
        .all(|f| f.index.is_multiple_of(w.path_stride)));
    for f in &w.path {
        assert_eq!(f.positions.len(), 1000);
        assert!(close(
            f.positions[7][0],
            base[7].position[0] + 0.1 * f.index as f64
        ));
    }

    let plot = swarm_paths::SwarmPaths.build(&run).expect("a swarm run");
    assert_eq!(plot.panels.len(), 4);
    assert!(
        plot.title
            .contains(&format!("one frame in {}", w.path_stride)),
        "{}",
        plot.title
    );
    for (p, tag) in plot.panels.iter().zip(["3d", "xy", "xz", "yz"]) {
        assert!(p.equal_aspect);
        let paths: Vec<_> = p.lines.iter().filter(|l| l.id.ends_with("/path")).collect();
        assert_eq!(paths.len(), 1000, "{tag}");
        assert!(paths
            .iter()
            .all(|l| l.width == 1 && l.points.len() == w.path.len()));
        assert!(
            paths.iter().all(|l| l.label.is_empty()),
            "no legend entry per agent"
        );
        let start = p
            .markers
            .iter()
            .find(|m| m.id == format!("{tag}/start"))
            .expect("start");
        let end = p
            .markers
            .iter()
            .find(|m| m.id == format!("{tag}/end"))
            .expect("end");
        assert_eq!((start.points.len(), end.points.len()), (1000, 1000));
        // The goal region's outline is closed.
        let goal = line(p, &format!("{tag}/goal"));
        assert_eq!(goal.first(), goal.last());
    }
    // The top view is x–y: agent 7's first sample and G's outline at R_G about q_G.
    let top = &plot.panels[1];
    let first = line(top, "xy/a7/path")[0];
    assert_eq!(first, (base[7].position[0], base[7].position[1]));
    for (x, y) in line(top, "xy/goal") {
        assert!(close(
            ((x - 110.0).powi(2) + (y - 110.0).powi(2)).sqrt(),
            80.0
        ));
    }
}

#[test]
fn the_3d_view_looks_from_beside_the_flight_so_it_runs_to_the_left() {
    use super::geometry::Oblique;
    // From around [10, 10, 10] to q_G = [50, 50, 80]: heading 45°, seen from 150°.
    let mut rng = Rng(29);
    let run = swarm_run(scenario(N4), (0..5).map(|_| frame(&mut rng, 4, 10.0, 1.0)));
    let w = run.swarm.as_ref().expect("swarm data");
    let az = swarm_paths::azimuth(w);
    assert_eq!(az, 150.0);
    let o = Oblique::from_angles(az, swarm_paths::ELEVATION_DEG);
    let leg = o.project([40.0, 40.0, 0.0]);
    assert!(leg.0 < -0.95 * 40.0 * 2f64.sqrt(), "runs left: {leg:?}");
    let plot = swarm_paths::SwarmPaths.build(&run).expect("a swarm run");
    assert!(
        plot.panels[0].title.contains("azimuth 150°"),
        "{}",
        plot.panels[0].title
    );
    // Any heading: a multiple of 5 in (−180, 180], the leg to the left.
    for k in 0..72 {
        let phi = (k as f64 * 5.0 + 2.0).to_radians();
        let mut w = w.clone();
        for f in &mut w.path {
            for q in &mut f.positions {
                *q = [
                    w.goal[0] - 30.0 * phi.cos(),
                    w.goal[1] - 30.0 * phi.sin(),
                    0.0,
                ];
            }
        }
        let az = swarm_paths::azimuth(&w);
        assert!(az > -180.0 && az <= 180.0 && az % 5.0 == 0.0, "{az}");
        let o = Oblique::from_angles(az, swarm_paths::ELEVATION_DEG);
        let u = o.u.dot(&aviary_interfaces::math::Vec3::new(
            phi.cos(),
            phi.sin(),
            0.0,
        ));
        assert!(u < -0.93, "heading {k}: u·leg = {u}");
    }
}

#[test]
fn every_swarm_figure_draws_to_svg_with_its_series_tagged() {
    let mut rng = Rng(17);
    let run = swarm_run(scenario(N4), (0..40).map(|_| frame(&mut rng, 4, 20.0, 8.0)));
    let figures: [(&dyn Figure, &[&str]); 4] = [
        (
            &swarm_paths::SwarmPaths,
            &["3d/a0/path", "xy/goal", "3d/obstacle/0", "yz/start"],
        ),
        (
            &separation::Separation,
            &["swarm/min_distance", "swarm/d_s"],
        ),
        (
            &formation::Formation,
            &["swarm/formation_max", "swarm/formation_tolerance"],
        ),
        (
            &goal_region::GoalRegion,
            &["a3/goal_distance", "swarm/goal_boundary"],
        ),
    ];
    for (f, ids) in figures {
        let mut plot = f.build(&run).expect("a swarm run");
        let colors = render::assign_colors(&mut plot);
        let svg = render::svg(&plot, &colors, (900, 700)).expect("draws");
        for id in ids {
            assert!(
                svg.contains(&format!("data-series=\"{id}\"")),
                "{}: no `{id}` in the SVG",
                f.name()
            );
        }
    }
}

#[test]
fn a_swarm_without_frames_draws_notes_not_errors() {
    let run = swarm_run(scenario(N4), std::iter::empty());
    for f in [
        &swarm_paths::SwarmPaths as &dyn Figure,
        &separation::Separation,
        &formation::Formation,
        &goal_region::GoalRegion,
    ] {
        let mut plot = f.build(&run).expect("a swarm run");
        assert!(
            plot.panels.iter().any(|p| p.note.is_some()),
            "{}: says why it is empty",
            f.name()
        );
        let colors = render::assign_colors(&mut plot);
        render::svg(&plot, &colors, (640, 480)).expect("draws");
    }
}
