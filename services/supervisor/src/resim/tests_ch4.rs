//! `resim()` of `reactive_ch4` recordings (the planning role picked by the recorded
//! `[strategy] kind`), on a small recording of a synthetic approach written the way the
//! recorder writes (the helpers of [`super::tests`]): what is fed and compared, and
//! where a changed `d₀` first diverges by the law.

use aviary_interfaces::msgs::{
    event_kind, AvoidanceState, Event, Header, Obstacles, Perception, State, SteeringCommand,
};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::schedule::Schedule;
use aviary_planning::node::EVENT_SOURCE;
use aviary_planning::strategies::ch4_params;
use aviary_planning::{sliding_variable, Ch4Strategy, Diagnostic, StrategyNode};

use super::tests::{write_mcap, TestChannel};
use super::*;

const CH4: &str = include_str!("../../../../sim/scenarios/ch4_single_ellipsoid.toml");
/// Frames 0..=LAST (2 s at 100 Hz): the sensed distance falls from 3 m to 1 m.
const LAST: u64 = 200;

fn scenario() -> Scenario {
    Scenario::from_toml_str(CH4, "ch4_single_ellipsoid.toml").expect("the shipped ch4 scenario")
}

/// A vehicle flying along −y at 1 m/s over an obstacle whose sensed surface it nears at
/// ḋ = −1 m/s, and what the ch4 planning node makes of it.
struct Approach {
    states: Vec<State>,
    obstacles: Vec<Obstacles>,
    steering: Vec<SteeringCommand>,
    avoidance: Vec<AvoidanceState>,
    switches: Vec<Event>,
}

fn obstacle_at(sc: &Scenario, frame: u64) -> Obstacles {
    let t = frame as f64 * sc.dt();
    let [x, y, z] = sc.vehicles[0].start;
    let d = 3.0 - t;
    Obstacles {
        header: Header::new(0, frame, Schedule::new(sc).stamp_ns(frame), 0),
        distance: d,
        distance_rate: -1.0,
        nearest_point: [x, y - t, z - d],
        tangent: [1.0, 0.0, 0.0],
        heading: [0.0, -1.0, 0.0],
        nearest: 0,
        cloud_points: 100,
        ..Default::default()
    }
}

fn approach() -> Approach {
    let sc = scenario();
    let sch = Schedule::new(&sc);
    let [x, y, z] = sc.vehicles[0].start;
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let states: Vec<State> = (0..=LAST)
        .step_by(sch.state_period as usize)
        .map(|f| State {
            header: Header::new(0, f, sch.stamp_ns(f), 0),
            position: [x, y - f as f64 * sc.dt(), z],
            velocity: [0.0, -1.0, 0.0],
            // Body x (the heading a) along −y.
            attitude: [h, 0.0, 0.0, -h],
            clearance: f64::INFINITY,
            ..Default::default()
        })
        .collect();
    let obstacles: Vec<Obstacles> = (0..=LAST)
        .step_by(sch.camera_period(0) as usize)
        .map(|f| obstacle_at(&sc, f))
        .collect();
    let mut node = StrategyNode::<Ch4Strategy>::new(&sc).expect("valid ch4 strategy");
    let mut a = Approach {
        states,
        obstacles,
        steering: Vec::new(),
        avoidance: Vec::new(),
        switches: Vec::new(),
    };
    for f in 0..=LAST {
        if let Some(s) = a.states.iter().find(|x| x.header.frame == f) {
            node.push_state(0, *s).expect("vehicle 0");
        }
        if let Some(o) = a.obstacles.iter().find(|x| x.header.frame == f) {
            node.push_observation(0, *o).expect("vehicle 0");
        }
        while let Some(o) = node.next_output(0).expect("step") {
            a.steering.push(o.command);
            if let Some(Diagnostic::Avoidance(d)) = o.diagnostic {
                a.avoidance.push(d);
            }
            a.switches.extend(o.mode_switch);
            assert!(o.fault.is_none(), "the approach is valid input");
        }
    }
    a
}

/// Inputs and outputs of `a`, plus what a ch4 run also records and planning must not
/// read: a perception channel (here with a layout from another build) and sim events.
fn channels(a: &Approach, extra_events: &[Event]) -> Vec<TestChannel> {
    let perceptions: Vec<Perception> = a
        .obstacles
        .iter()
        .map(|o| Perception {
            header: o.header,
            distance: o.distance,
            ..Default::default()
        })
        .collect();
    let mut perception = TestChannel::of("/v0/perception", &perceptions, |m| m.header.stamp_ns);
    perception.layout_hash ^= 1;
    let goal = Event::new(
        a.states[3].header,
        event_kind::GOAL_REACHED,
        0,
        0.0,
        "sim",
        "",
    );
    let mut events: Vec<Event> = a.switches.iter().copied().chain([goal]).collect();
    events.extend_from_slice(extra_events);
    events.sort_by_key(|e| e.header.frame);
    let stamp = |h: &Header| h.stamp_ns;
    vec![
        TestChannel::of("/v0/state", &a.states, |m| stamp(&m.header)),
        TestChannel::of("/v0/obstacles", &a.obstacles, |m| stamp(&m.header)),
        perception,
        TestChannel::of("/v0/avoidance", &a.avoidance, |m| stamp(&m.header)),
        TestChannel::of("/v0/steering", &a.steering, |m| stamp(&m.header)),
        TestChannel::of("/v0/events", &events, |m| stamp(&m.header)),
    ]
}

fn resim_of(name: &str, channels: &[TestChannel], set: &[&str]) -> ResimReport {
    let path = write_mcap(name, Some(CH4), channels);
    let mut args = ResimArgs::new(&path, ResimService::Planning);
    args.set = set
        .iter()
        .map(|s| s.parse().expect("a valid --set"))
        .collect();
    let report = resim(&args);
    let _ = std::fs::remove_file(&path);
    report.unwrap_or_else(|e| panic!("resim: {e}"))
}

#[test]
fn a_ch4_recording_is_reproduced_bit_for_bit_reading_only_what_the_strategy_reads() {
    let a = approach();
    assert_eq!(a.steering.len(), LAST as usize + 1, "one step per frame");
    assert!(!a.switches.is_empty(), "R1 fires on the approach");
    let report = resim_of("ch4-same", &channels(&a, &[]), &[]);
    let text = report.to_string();
    assert!(report.identical(), "{text}");
    assert!(text.starts_with("no divergence: 201 frames, "), "{text}");
    assert!(text.contains("planning resim (reactive_ch4) of "), "{text}");
    let stats = |t| report.topics[&(0, t)];
    assert_eq!(
        stats(OutputTopic::Steering).identical,
        a.steering.len() as u64
    );
    assert_eq!(
        stats(OutputTopic::Avoidance).identical,
        a.avoidance.len() as u64
    );
    assert_eq!(
        stats(OutputTopic::ModeSwitch).identical,
        a.switches.len() as u64
    );
    assert_eq!(
        report.topics.keys().map(|(_, t)| *t).collect::<Vec<_>>(),
        [
            OutputTopic::Avoidance,
            OutputTopic::Steering,
            OutputTopic::ModeSwitch
        ],
        "no faults on either side: not listed\n{text}"
    );
    // Fed: the states and the obstacles (not the perceptions, nor the sim's event).
    assert_eq!(report.inputs, (a.states.len() + a.obstacles.len()) as u64);
}

/// σ_d = ḋ + χ(d − d₀) with χ saturated at ±γδ: d₀ = 1.0 and 1.2 give the same σ_d,
/// hence the same step, while d ≥ 1.2 + δ; R1 (d ≤ C) does not involve d₀ and fires
/// first. The first divergence is the first step whose observation has d < 1.2 + δ, in
/// σ_d alone (σ_d < 0 throughout at ḋ = −1: u = −Γ ū sgn(σ_d) i_n is unchanged).
#[test]
fn a_changed_d0_diverges_first_where_the_sliding_variable_leaves_saturation() {
    let a = approach();
    let sc = scenario();
    let p = ch4_params(&sc).expect("ch4 parameters");
    let sch = Schedule::new(&sc);
    let sigma = |k: u64, d0: f64| {
        let o = obstacle_at(&sc, Schedule::last_due(sch.camera_period(0), k));
        sliding_variable(o.distance, o.distance_rate, d0, p.gamma, p.delta)
    };
    let k = (0..=LAST)
        .find(|k| sigma(*k, p.d0) != sigma(*k, 1.2))
        .expect("d falls below 1.2 + δ");
    let switch = a.switches[0].header.frame;
    assert!(
        0 < switch && switch < k,
        "R1 at {switch}, σ_d differs at {k}"
    );

    let report = resim_of("ch4-d0", &channels(&a, &[]), &["strategy.d0=1.2"]);
    let text = report.to_string();
    let d = report.first_divergence().expect("d₀ = 1.2 diverges");
    assert_eq!((d.frame, d.topic), (k, OutputTopic::Avoidance), "{text}");
    let DivergenceKind::Fields(fields) = &d.kind else {
        panic!("frame {k} is compared: {d:?}");
    };
    let names: Vec<&str> = fields.iter().map(|f| f.field.as_str()).collect();
    assert_eq!(names, ["sliding_variable"], "{text}");
    assert_eq!(
        report.topics[&(0, OutputTopic::Steering)].divergent,
        0,
        "{text}"
    );
    assert_eq!(report.topics[&(0, OutputTopic::ModeSwitch)].divergent, 0);
    assert!(
        text.starts_with(&format!(
            "first divergence at frame {k} (t = {:.3} s), vehicle 0, topic /v0/avoidance: \
             sliding_variable: recorded ",
            sch.stamp_ns(k) as f64 * 1e-9
        )),
        "{text}"
    );
    assert!(text.contains("  --set strategy.d0=1.2\n"), "{text}");
}

#[test]
fn a_changed_command_and_a_fault_only_recorded_are_found() {
    let mut a = approach();
    a.steering[40].speed += 0.25;
    let fault = Event::new(
        a.steering[10].header,
        event_kind::FAULT,
        0,
        0.0,
        EVENT_SOURCE,
        "vehicle 0: reactive_ch4: invalid obstacle observation",
    );
    let report = resim_of("ch4-changed", &channels(&a, &[fault]), &[]);
    let text = report.to_string();
    assert_eq!(report.divergent_outputs, 2, "{text}");
    let first = &report.divergences[0];
    assert_eq!(
        (first.frame, first.topic, &first.kind),
        (10, OutputTopic::Fault, &DivergenceKind::MissingInResim),
        "{text}"
    );
    let second = &report.divergences[1];
    assert_eq!((second.frame, second.topic), (40, OutputTopic::Steering));
    assert!(
        text.contains(
            "  /v0/events (planning faults): 0 compared, 0 identical, 0 divergent, 1 missing, \
             0 extra\n"
        ),
        "{text}"
    );
    assert!(
        text.contains(
            "  frame 40 (t = 0.400 s), vehicle 0, /v0/steering:\n    speed: recorded 1.25 \
             resim 1 "
        ),
        "{text}"
    );
}
