//! Planner benchmark (issue 4 §4): one step of the thesis ch5 reactive trajectory
//! generator and of the ch4 navigation law, in ns.
//!
//! - `planning_step/{pure_pursuit,r1_switch,obstacle_avoidance}`: the law,
//!   [`aviary_planning::step`] (rules R1/R2, pure pursuit or the avoidance law,
//!   reference model), from a fixed planner state and input. `r1_switch` is the step at
//!   which R1 fires (it builds the plane of avoidance).
//! - `planning_node/{pure_pursuit,obstacle_avoidance}`: what the planning process runs
//!   per planning frame, [`PlanningNode::push_state`] + [`PlanningNode::next_output`]
//!   (input join, the law, the reference message), on a cloned node (the clone is not
//!   timed).
//!
//! - `ch4_step/{pure_pursuit,r1_switch,obstacle_avoidance}`: one step of the thesis ch4
//!   law, [`aviary_planning::reactive_ch4::step`], on a 2 m sphere scene with the ch. 4
//!   parameters (module `ch4_scene`), plus `ch4_step/ch5_baseline`, the ch5
//!   `obstacle_avoidance` step again, as the same-run baseline.
//!
//! Inputs come from the default scenario (`sim/scenarios/default.toml`: start
//! (0, 0, 2), goal (0, 8, 2), a 0.5 m sphere at (0, 4, 2), i_T = (0, 2, −1), its
//! `[strategy]` parameters, 100 Hz planning, 30 Hz camera), flown once at set-up with
//! perfect tracking (the vehicle is where the reference is) and an exact perception of
//! the sphere (nearest point, distance, its rate): `pure_pursuit` is t = 0.3 s (sphere
//! seen, d > C), `obstacle_avoidance` is 0.5 s after R1 fired.
//!
//! ```sh
//! cargo bench -p aviary-planning --bench step
//! cargo bench -p aviary-planning --bench step -- --test   # smoke: each once
//! ```

use std::f64::consts::FRAC_1_SQRT_2;
use std::hint::black_box;
use std::time::Duration;

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{
    Header, Perception, State, MODE_OBSTACLE_AVOIDANCE, MODE_PURE_PURSUIT,
};
use aviary_interfaces::scenario::{ObstacleConfig, Scenario};
use aviary_interfaces::schedule::Schedule;
use aviary_planning::{
    step, Ch5Params, Ch5State, Mode, ObstacleObservation, PlannerInput, PlanningNode,
};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

/// Planner steps (100 Hz) from the start to the `pure_pursuit` sample.
const PURSUIT_STEP: usize = 30;
/// Planner steps after R1 to the `obstacle_avoidance` sample.
const AVOIDANCE_AFTER_SWITCH: usize = 50;

fn scenario() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../sim/scenarios/default.toml"
    );
    Scenario::from_file(path).expect("the shipped default scenario is valid")
}

/// The default scenario's sphere.
struct Sphere {
    center: Vec3,
    radius: f64,
}

impl Sphere {
    fn of(sc: &Scenario) -> Sphere {
        match sc.world.obstacles.first() {
            Some(ObstacleConfig::Sphere { center, radius }) => Sphere {
                center: Vec3::from(*center),
                radius: *radius,
            },
            other => panic!("the default scenario's obstacle is a sphere, got {other:?}"),
        }
    }

    /// What sensing reports for a vehicle at `p` moving at `v`.
    fn observe(&self, p: Vec3, v: Vec3, safe_direction: Vec3) -> ObstacleObservation {
        let rel = p - self.center;
        let n = rel / rel.norm();
        ObstacleObservation {
            distance: rel.norm() - self.radius,
            distance_rate: v.dot(&n),
            nearest_point: self.center + n * self.radius,
            safe_direction,
            heading_intersects: {
                let (h, c) = (v.normalize(), self.center - p);
                let t = c.dot(&h);
                t > 0.0 && c.norm_squared() - t * t <= self.radius * self.radius
            },
        }
    }
}

/// A planner state and the input of the step benchmarked from it.
#[derive(Clone, Copy)]
struct Sample {
    state: Ch5State,
    input: PlannerInput,
}

/// Flies the law with perfect tracking; returns the pursuit, switch and avoidance samples.
fn law_samples(sc: &Scenario, params: &Ch5Params, dt: f64) -> [Sample; 3] {
    let vehicle = &sc.vehicles[0];
    let (start, goal) = (Vec3::from(vehicle.start), Vec3::from(vehicle.goal));
    let i_t = Vec3::from(vehicle.i_t.expect("the default vehicle has i_T"));
    let sphere = Sphere::of(sc);
    let mut state = Ch5State::new(start, Vec3::zeros(), goal, params).expect("valid start");
    let (mut pursuit, mut switch) = (None, None);
    for k in 0.. {
        assert!(k < 10_000, "R1 never fired on the default scenario");
        let r = &state.reference;
        let input = PlannerInput {
            goal,
            dt,
            obstacle: Some(sphere.observe(r.position, r.velocity(), i_t)),
        };
        let sample = Sample { state, input };
        let out = step(&mut state, params, &input);
        if k == PURSUIT_STEP {
            assert_eq!(out.mode, Mode::PurePursuit, "still pursuing at step {k}");
            assert!(out.switch.is_none() && out.distance.is_finite());
            pursuit = Some(sample);
        }
        if let Some((switched_at, _)) = switch {
            if k == switched_at + AVOIDANCE_AFTER_SWITCH {
                assert_eq!(out.mode, Mode::ObstacleAvoidance, "still avoiding at {k}");
                let (_, at_switch) = switch.expect("set");
                return [pursuit.expect("set"), at_switch, sample];
            }
        } else if out.mode == Mode::ObstacleAvoidance {
            switch = Some((k, sample));
        }
    }
    unreachable!()
}

/// Sensing's message for a vehicle at `p` moving at `v`, of `frame`.
fn perception(sc: &Scenario, frame: u64, p: Vec3, v: Vec3) -> Perception {
    let i_t = Vec3::from(sc.vehicles[0].i_t.expect("the default vehicle has i_T"));
    let o = Sphere::of(sc).observe(p, v, i_t);
    Perception {
        header: Header::new(0, frame, Schedule::new(sc).stamp_ns(frame), 0),
        distance: o.distance,
        distance_rate: o.distance_rate,
        nearest_point: o.nearest_point.into(),
        safe_direction: o.safe_direction.into(),
        cloud_points: 3000,
        obstacle_seen: 1,
        heading_intersects: u32::from(o.heading_intersects),
        remembered_points: 0,
    }
}

/// The sim's state message for a vehicle at `p` moving at `v`, of `frame`.
fn state_msg(sc: &Scenario, frame: u64, p: Vec3, v: Vec3) -> State {
    State {
        header: Header::new(0, frame, Schedule::new(sc).stamp_ns(frame), 0),
        position: p.into(),
        velocity: v.into(),
        // Level, yawed 90° (facing the course, +y).
        attitude: [FRAC_1_SQRT_2, 0.0, 0.0, FRAC_1_SQRT_2],
        clearance: f64::INFINITY,
        ..Default::default()
    }
}

/// A node fed up to (not including) the state of a planning frame, and that state.
struct NodeSample {
    node: PlanningNode,
    state: State,
}

/// Runs the node frame by frame with perfect tracking (states at the state rate,
/// perceptions at the camera rate); returns the pursuit and avoidance samples.
fn node_samples(sc: &Scenario) -> [NodeSample; 2] {
    let sch = Schedule::new(sc);
    let mut node = PlanningNode::new(sc).expect("valid strategy");
    let (mut p, mut v) = (Vec3::from(sc.vehicles[0].start), Vec3::zeros());
    let (mut pursuit, mut switched_at) = (None, None);
    let pursuit_frame = PURSUIT_STEP as u64 * sch.planning_period;
    for frame in 0..sch.final_frame {
        if Schedule::due(sch.camera_period(0), frame) {
            node.push_perception(0, perception(sc, frame, p, v))
                .expect("vehicle 0");
        }
        if Schedule::due(sch.state_period, frame) {
            let msg = state_msg(sc, frame, p, v);
            let due = Schedule::due(sch.planning_period, frame);
            if due && frame == pursuit_frame {
                pursuit = Some(NodeSample {
                    node: node.clone(),
                    state: msg,
                });
            }
            if due
                && switched_at.is_some_and(|s: u64| {
                    frame == s + AVOIDANCE_AFTER_SWITCH as u64 * sch.planning_period
                })
            {
                let avoidance = NodeSample {
                    node: node.clone(),
                    state: msg,
                };
                let samples = [pursuit.expect("set"), avoidance];
                for (s, mode) in samples
                    .iter()
                    .zip([MODE_PURE_PURSUIT, MODE_OBSTACLE_AVOIDANCE])
                {
                    let mut node = s.node.clone();
                    node.push_state(0, s.state).expect("vehicle 0");
                    let out = node.next_output(0).expect("step").expect("due");
                    assert_eq!(out.reference.mode, mode, "mode of the node sample");
                }
                return samples;
            }
            node.push_state(0, msg).expect("vehicle 0");
        }
        while let Some(out) = node.next_output(0).expect("step") {
            p = Vec3::from(out.reference.position);
            v = Vec3::from(out.reference.velocity);
            if out.mode_switch.is_some() && switched_at.is_none() {
                switched_at = Some(out.reference.header.frame);
            }
        }
    }
    panic!("R1 never fired on the default scenario")
}

fn planning_benches(c: &mut Criterion) {
    let sc = scenario();
    let params = aviary_planning::strategies::ch5_params(&sc).expect("valid strategy");
    params.validate().expect("valid strategy");
    let node = PlanningNode::new(&sc).expect("valid strategy");

    let mut group = c.benchmark_group("planning_step");
    let samples = law_samples(&sc, &params, node.dt());
    for (name, sample) in ["pure_pursuit", "r1_switch", "obstacle_avoidance"]
        .into_iter()
        .zip(samples)
    {
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut state = black_box(sample.state);
                step(&mut state, &params, black_box(&sample.input))
            })
        });
    }
    group.finish();

    let mut group = c.benchmark_group("planning_node");
    for (name, sample) in ["pure_pursuit", "obstacle_avoidance"]
        .into_iter()
        .zip(node_samples(&sc))
    {
        group.bench_function(name, |b| {
            b.iter_batched(
                || sample.node.clone(),
                |mut node| {
                    node.push_state(0, black_box(sample.state))
                        .expect("vehicle 0");
                    let out = node.next_output(0).expect("step");
                    assert!(out.is_some(), "the step is due and its input is there");
                    (node, out)
                },
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

/// Chapter-4 bench scene (thesis ch. 4 values, `Ch4Params::default()`): a 2 m sphere at
/// (0, 8, 0) on the course from (0, 0, 0.3) to G = (0, 16, 0.3), flown by the
/// nonholonomic model of eq. `equ:ch4:model3D` at 100 Hz with an exact observation (d,
/// ḋ, nearest point, the tangent of minimal angle, the heading test).
mod ch4_scene {
    use aviary_interfaces::math::Vec3;
    use aviary_planning::reactive_ch4::step;
    use aviary_planning::{Ch4Input, Ch4Observation, Ch4Params, Ch4State, Mode};
    use aviary_sim::dynamics::nonholonomic3d::{
        self, Nonholonomic3dInput, Nonholonomic3dLimits, Nonholonomic3dState,
    };

    pub const DT: f64 = 0.01;
    const CENTRE: Vec3 = Vec3::new(0.0, 8.0, 0.0);
    const RADIUS: f64 = 2.0;
    const START: Vec3 = Vec3::new(0.0, 0.0, 0.3);
    pub const GOAL: Vec3 = Vec3::new(0.0, 16.0, 0.3);

    fn observe(s: &Vec3, a: &Vec3, speed: f64) -> Ch4Observation {
        let rel = s - CENTRE;
        let grad = rel / rel.norm();
        let axis = -grad;
        let beta = (RADIUS / rel.norm()).asin();
        let side = (a - axis * axis.dot(a))
            .try_normalize(1e-9)
            .unwrap_or_else(Vec3::z);
        let along = (CENTRE - s).dot(a);
        let miss2 = rel.norm_squared() - along * along;
        Ch4Observation {
            distance: rel.norm() - RADIUS,
            distance_rate: speed * a.dot(&grad),
            nearest_point: CENTRE + grad * RADIUS,
            tangent: axis * beta.cos() + side * beta.sin(),
            obstacle_id: 0,
            heading_intersects: along > 0.0 && miss2 < RADIUS * RADIUS,
        }
    }

    /// A strategy state and the input of the step benchmarked from it.
    #[derive(Clone, Copy)]
    pub struct Sample {
        pub state: Ch4State,
        pub input: Ch4Input,
    }

    /// Flies the scene; returns the samples at 0.3 s (pursuit, the sphere seen beyond
    /// C), at R1 (builds the plane of avoidance) and 0.5 s after R1 (the law).
    pub fn samples(params: &Ch4Params) -> [Sample; 3] {
        let limits = Nonholonomic3dLimits {
            v_max: params.v_bar,
            u_bar: params.u_bar,
        };
        let mut vehicle = Nonholonomic3dState {
            position: START,
            heading: (GOAL - START).normalize(),
        };
        let mut state = Ch4State::new();
        let (mut pursuit, mut switch) = (None, None);
        for k in 0..10_000 {
            let (s, a) = (vehicle.position, vehicle.heading);
            let input = Ch4Input {
                position: s,
                heading: a,
                goal: GOAL,
                dt: DT,
                obstacle: Some(observe(&s, &a, params.v_bar)),
            };
            let sample = Sample { state, input };
            let out = step(&mut state, params, &input);
            if k == 30 {
                assert_eq!(out.mode, Mode::PurePursuit);
                pursuit = Some(sample);
            }
            match switch {
                Some((at, r1)) if k == at + 50 => {
                    assert_eq!(out.mode, Mode::ObstacleAvoidance, "still avoiding");
                    return [pursuit.expect("set"), r1, sample];
                }
                None if out.mode == Mode::ObstacleAvoidance => switch = Some((k, sample)),
                _ => {}
            }
            let u = Nonholonomic3dInput {
                speed: out.speed,
                turn_rate: out.turn_rate,
            };
            nonholonomic3d::step(&limits, &mut vehicle, &u, DT).expect("feasible input");
        }
        panic!("R1 never fired on the ch4 bench scene")
    }
}

/// `ch4_step/{pure_pursuit,r1_switch,obstacle_avoidance}`: one step of the thesis ch4
/// law, [`aviary_planning::reactive_ch4::step`] (rules, pursuit or the avoidance law in
/// the plane of avoidance), from a fixed state and input; `ch4_step/ch5_baseline` is
/// the ch5 `obstacle_avoidance` step of `planning_step`, repeated in this group as the
/// same-run baseline.
fn ch4_benches(c: &mut Criterion) {
    let params = aviary_planning::Ch4Params::default();
    params.validate().expect("valid ch4 parameters");
    let mut group = c.benchmark_group("ch4_step");
    for (name, sample) in ["pure_pursuit", "r1_switch", "obstacle_avoidance"]
        .into_iter()
        .zip(ch4_scene::samples(&params))
    {
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut state = black_box(sample.state);
                aviary_planning::reactive_ch4::step(&mut state, &params, black_box(&sample.input))
            })
        });
    }
    let sc = scenario();
    let ch5 = aviary_planning::strategies::ch5_params(&sc).expect("valid strategy");
    let dt = PlanningNode::new(&sc).expect("valid strategy").dt();
    let [_, _, baseline] = law_samples(&sc, &ch5, dt);
    group.bench_function("ch5_baseline", |b| {
        b.iter(|| {
            let mut state = black_box(baseline.state);
            step(&mut state, &ch5, black_box(&baseline.input))
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // Shorter than criterion's 3 s + 5 s so that all the benches run in about 2 min.
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = planning_benches, ch4_benches
}
criterion_main!(benches);
