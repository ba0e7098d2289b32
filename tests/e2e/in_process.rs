//! The in-process runner (`aviary_supervisor::in_process`) against the real process
//! group, and property tests that use it.
//!
//! Golden: a shipped scenario run in one thread publishes exactly the messages the
//! process group records — every state, perception, obstacles, command, steering,
//! avoidance and event payload, byte for byte but the bus-filled `header.seq` — for a
//! kinematic chapter-4 run (sim → sensing → planning → sim) and the default chapter-5
//! quadrotor run (with control). So a test written against the runner holds for the
//! processes (STYLE §10).
//!
//! Property: on ten more random-T_i seeds (6–15; the process tests fly 1–5) the ch. 4
//! single-ellipsoid course, in-process, reaches G, keeps the exact clearance ≥ d₀ −
//! 0.1 m while avoiding and above `d_safe` throughout.

use std::collections::BTreeMap;

use aviary_interfaces::msgs::{AvoidanceState, State, MODE_OBSTACLE_AVOIDANCE};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::{parse_spec, TopicKind};
use aviary_supervisor::in_process::{InProcessGroup, Trace};

use crate::support::{
    assert_nothing_left, run, shipped_scenario, spawned_pids, Recording, Scratch,
};

/// The rows compared with the recording.
const COMPARED: [TopicKind; 8] = [
    TopicKind::State,
    TopicKind::Perception,
    TopicKind::Obstacles,
    TopicKind::Reference,
    TopicKind::Command,
    TopicKind::Steering,
    TopicKind::Avoidance,
    TopicKind::Events,
];

/// Offset of `header.seq` in every message (the header comes first: stamp, frame, seq).
const SEQ: std::ops::Range<usize> = 16..24;

fn without_seq(mut bytes: Vec<u8>) -> Vec<u8> {
    bytes[SEQ].fill(0);
    bytes
}

/// Per (row, vehicle), the payloads in publishing order; events (several publishers)
/// sorted.
type Streams = BTreeMap<(TopicKind, u32), Vec<Vec<u8>>>;

fn sorted_events(mut streams: Streams) -> Streams {
    for ((kind, _), payloads) in streams.iter_mut() {
        if *kind == TopicKind::Events {
            payloads.sort();
        }
    }
    streams
}

fn recorded_streams(rec: &Recording) -> Streams {
    let mut out = Streams::new();
    for m in &rec.messages {
        let Some((spec, Some(v), _)) = parse_spec(m.topic.trim_start_matches('/')) else {
            continue;
        };
        if COMPARED.contains(&spec.kind) {
            // The CDR encapsulation header (4 bytes), then the message's bytes.
            let body = m.data[4..].to_vec();
            out.entry((spec.kind, v))
                .or_default()
                .push(without_seq(body));
        }
    }
    sorted_events(out)
}

fn traced_streams(trace: &Trace) -> Streams {
    let mut out = Streams::new();
    for m in trace.messages.iter().filter(|m| COMPARED.contains(&m.kind)) {
        out.entry((m.kind, m.vehicle))
            .or_default()
            .push(without_seq(m.bytes.clone()));
    }
    sorted_events(out)
}

fn in_process(scenario: &Scenario) -> Trace {
    InProcessGroup::new(scenario)
        .and_then(InProcessGroup::run)
        .unwrap_or_else(|e| panic!("in-process run of {}: {e}", scenario.name))
}

fn assert_same_as_processes(file: &str, tag: &str) {
    let scratch = Scratch::new(tag);
    let out = run(&shipped_scenario(file), &scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "{file} must succeed\n{t}");
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);
    let recorded = recorded_streams(&Recording::read(&scratch.record));
    let scenario = Scenario::from_file(shipped_scenario(file)).expect("shipped scenario");
    let traced = traced_streams(&in_process(&scenario));
    assert_eq!(
        recorded.keys().collect::<Vec<_>>(),
        traced.keys().collect::<Vec<_>>(),
        "{file}: the same topics"
    );
    for (key, rec) in &recorded {
        let tr = &traced[key];
        assert_eq!(rec.len(), tr.len(), "{file} {key:?}: message counts");
        if let Some(i) = rec.iter().zip(tr).position(|(a, b)| a != b) {
            panic!("{file} {key:?}: message #{i} differs from the recording");
        }
    }
    assert!(
        recorded.values().map(Vec::len).sum::<usize>() > 1000,
        "{file}: a real run"
    );
}

#[test]
fn in_process_ch4_run_publishes_what_the_processes_record() {
    assert_same_as_processes("ch4_single_ellipsoid.toml", "inproc-ch4");
}

#[test]
fn in_process_ch5_run_publishes_what_the_processes_record() {
    assert_same_as_processes("default.toml", "inproc-ch5");
}

#[test]
fn in_process_random_tangents_keep_d0_and_reach_g() {
    let path = shipped_scenario("ch4_single_ellipsoid.toml");
    let text = std::fs::read_to_string(&path).expect("shipped scenario");
    for seed in 6..16u64 {
        let variant = text.replace(
            "tangent = \"optimal\"",
            &format!("tangent = \"random\"\nseed = {seed}"),
        );
        let sc = Scenario::from_toml_str(&variant, &format!("random seed {seed}"))
            .expect("valid variant");
        // d₀ of the scenario, and ch4_ellipsoids.rs's tolerance.
        let (d0, tolerance) = (1.0, 0.1);
        let trace = in_process(&sc);
        let states: Vec<State> = trace.of(TopicKind::State, 0);
        let last = states.last().expect("states");
        let to_goal = (0..3)
            .map(|i| (last.position[i] - sc.vehicles[0].goal[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            to_goal <= sc.success.goal_tolerance,
            "seed {seed}: ended {to_goal} m from G"
        );
        let lowest = states
            .iter()
            .map(|s| s.clearance)
            .fold(f64::INFINITY, f64::min);
        assert!(
            lowest >= sc.success.min_clearance,
            "seed {seed}: clearance {lowest} below d_safe"
        );
        let avoiding: Vec<u64> = trace
            .of::<AvoidanceState>(TopicKind::Avoidance, 0)
            .iter()
            .filter(|a| a.mode == MODE_OBSTACLE_AVOIDANCE)
            .map(|a| a.header.frame)
            .collect();
        assert!(!avoiding.is_empty(), "seed {seed}: never avoided");
        let worst = states
            .iter()
            .filter(|s| avoiding.binary_search(&s.header.frame).is_ok())
            .map(|s| s.clearance)
            .fold(f64::INFINITY, f64::min);
        assert!(
            worst >= d0 - tolerance,
            "seed {seed}: clearance {worst} while avoiding"
        );
    }
}
