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
//! The same holds for a swarm run (the ch. 8 n = 4 case: sim → every consensus process
//! → sim): every agent's element of `swarm/state`, `swarm/beacon`, `swarm/flocking`
//! and `swarm/acceleration`, and every agent's event on `/events`.
//!
//! Property: on ten more random-T_i seeds (6–15; the process tests fly 1–5) the ch. 4
//! single-ellipsoid course, in-process, reaches G, keeps the exact clearance ≥ d₀ −
//! 0.1 m while avoiding and above `d_safe` throughout.

use std::collections::BTreeMap;

use aviary_interfaces::msgs::{
    AccelerationCommand, AgentState, AvoidanceState, Beacon, Event, FlockingState, State,
    MODE_OBSTACLE_AVOIDANCE,
};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::{parse_spec, TopicKind};
use aviary_interfaces::zero_copy::{as_bytes, PlainOldDataWithoutPadding};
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

/// The swarm rows compared, one stream per agent (events: from `/events`).
const SWARM: [TopicKind; 5] = [
    TopicKind::SwarmState,
    TopicKind::Beacon,
    TopicKind::Flocking,
    TopicKind::Acceleration,
    TopicKind::Events,
];

/// Per (row, agent), the recorded elements of each swarm slice and the agents' events.
fn recorded_swarm_streams(rec: &Recording) -> Streams {
    fn add<E: PlainOldDataWithoutPadding>(out: &mut Streams, rec: &Recording, kind: TopicKind) {
        for (h, elements) in rec.swarm::<E>(&format!("/{}", kind.spec().pattern)) {
            for (k, e) in elements.iter().enumerate() {
                out.entry((kind, h.first + k as u32))
                    .or_default()
                    .push(as_bytes(e).to_vec());
            }
        }
    }
    let mut out = Streams::new();
    add::<AgentState>(&mut out, rec, TopicKind::SwarmState);
    add::<Beacon>(&mut out, rec, TopicKind::Beacon);
    add::<FlockingState>(&mut out, rec, TopicKind::Flocking);
    add::<AccelerationCommand>(&mut out, rec, TopicKind::Acceleration);
    for e in rec.decode::<Event>("/events") {
        out.entry((TopicKind::Events, e.header.vehicle))
            .or_default()
            .push(without_seq(as_bytes(&e).to_vec()));
    }
    sorted_events(out)
}

#[test]
fn in_process_swarm_run_publishes_what_the_consensus_processes_record() {
    let file = "ch8_n4_obstacle.toml";
    let scratch = Scratch::new("inproc-ch8");
    let out = run(&shipped_scenario(file), &scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "{file} must succeed\n{t}");
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);
    let recorded = recorded_swarm_streams(&Recording::read(&scratch.record));
    let scenario = Scenario::from_file(shipped_scenario(file)).expect("shipped scenario");
    let trace = in_process(&scenario);
    let mut traced = Streams::new();
    for m in trace.messages.iter().filter(|m| SWARM.contains(&m.kind)) {
        let bytes = match m.kind {
            TopicKind::Events => without_seq(m.bytes.clone()),
            _ => m.bytes.clone(),
        };
        traced.entry((m.kind, m.vehicle)).or_default().push(bytes);
    }
    let traced = sorted_events(traced);
    let keys = |s: &Streams| s.keys().copied().collect::<Vec<_>>();
    assert_eq!(keys(&recorded), keys(&traced), "{file}: the same streams");
    for (key, rec) in &recorded {
        let tr = &traced[key];
        assert_eq!(rec.len(), tr.len(), "{file} {key:?}: element counts");
        if let Some(i) = rec.iter().zip(tr).position(|(a, b)| a != b) {
            panic!("{file} {key:?}: element #{i} differs from the recording");
        }
    }
    // Four agents, each with its state, beacon, law record and command streams (and
    // its goal event) over a whole run.
    assert!(recorded.len() >= 16, "{:?}", keys(&recorded));
    assert!(recorded[&(TopicKind::Acceleration, 3)].len() > 1000);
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
