//! Controller benchmark (issue 4 §4): one step of the ch5/ch7 SMC + differential-
//! flatness tracking controller, in ns.
//!
//! - `control_step/smc_flatness`: the law, [`aviary_control::step`] (σ, a_cmd, tilt
//!   limit, thrust, R_des from z_B,des and ψ_r), from fixed inputs.
//! - `control_node/next_output`: what the control process runs per control frame,
//!   [`ControlNode::push_state`] + [`ControlNode::next_output`] (input join, the law,
//!   the command message), on a cloned node (the clone is not timed).
//!
//! Inputs come from the default scenario (`sim/scenarios/default.toml`: its vehicle,
//! research_1kg preset, and `[control]` gains C1, C2, μ; 100 Hz control): the node flies
//! the simulator's vehicle (`aviary_sim::vehicle::SimVehicle`, attitude controller + RK4
//! at 1 kHz) for 2 s after a reference that leaves the start towards the goal (+y) with
//! speed 0.5 tanh(t) [m/s] and ψ_r = 90°; the sample is the frame at t = 2 s, so the
//! state carries a real tracking error, tilt and rotor state.
//!
//! ```sh
//! cargo bench -p aviary-control --bench step
//! cargo bench -p aviary-control --bench step -- --test   # smoke: each once
//! ```

use std::hint::black_box;
use std::time::Duration;

use aviary_control::node::ControlNode;
use aviary_control::{step, ReferencePoint, SmcParams, VehicleKinematics};
use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{Header, State, TrajectoryReference};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::schedule::Schedule;
use aviary_sim::vehicle::SimVehicle;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

/// Flight time before the sample [s].
const SAMPLE_AT_S: f64 = 2.0;

fn scenario() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../sim/scenarios/default.toml"
    );
    Scenario::from_file(path).expect("the shipped default scenario is valid")
}

/// The reference of planning frame `frame`: along +y from the start, V = 0.5 tanh(t).
fn reference(sc: &Scenario, frame: u64) -> TrajectoryReference {
    let t = frame as f64 * sc.dt();
    let start = Vec3::from(sc.vehicles[0].start);
    let (s, v, a) = (0.5 * t.cosh().ln(), 0.5 * t.tanh(), 0.5 / t.cosh().powi(2));
    TrajectoryReference {
        header: Header::new(0, frame, Schedule::new(sc).stamp_ns(frame), 0),
        position: (start + Vec3::y() * s).into(),
        velocity: (Vec3::y() * v).into(),
        acceleration: (Vec3::y() * a).into(),
        yaw: 90f64.to_radians(),
        ..Default::default()
    }
}

/// The law's inputs, and a node fed up to (not including) the state of a control frame
/// with that state.
struct Sample {
    params: SmcParams,
    kinematics: VehicleKinematics,
    reference: ReferencePoint,
    node: ControlNode,
    state: State,
}

/// Flies the node on the simulator until `SAMPLE_AT_S`.
fn sample(sc: &Scenario) -> Sample {
    let sch = Schedule::new(sc);
    let mut node = ControlNode::new(sc).expect("valid gains");
    let world = aviary_sim::scene::world_from_config(&sc.world).expect("valid world");
    let mut sensors = aviary_sim::sensors::SensorFactory::default();
    let mut vehicle = SimVehicle::new(0, sc, &world, &mut sensors).expect("valid vehicle");
    let sample_frame = Schedule::last_due(sch.control_period, (SAMPLE_AT_S / sc.dt()) as u64);
    for frame in 0.. {
        let stamp = sch.stamp_ns(frame);
        if Schedule::due(sch.planning_period, frame) {
            node.push_reference(0, reference(sc, frame))
                .expect("vehicle 0");
        }
        if Schedule::due(sch.state_period, frame) {
            let msg = vehicle.state_message(frame, stamp);
            if frame == sample_frame {
                let r = reference(sc, Schedule::last_due(sch.planning_period, frame));
                return Sample {
                    params: *node.params(0).expect("vehicle 0"),
                    kinematics: VehicleKinematics {
                        position: msg.position(),
                        velocity: msg.velocity(),
                        attitude: msg.attitude(),
                    },
                    reference: ReferencePoint {
                        position: Vec3::from(r.position),
                        velocity: Vec3::from(r.velocity),
                        acceleration: Vec3::from(r.acceleration),
                        yaw: r.yaw,
                    },
                    node,
                    state: msg,
                };
            }
            node.push_state(0, msg).expect("vehicle 0");
        }
        while let Some(cmd) = node.next_output(0).expect("vehicle 0") {
            vehicle.apply_command(&cmd).expect("a valid command");
        }
        vehicle.step(sc.dt()).expect("valid step");
    }
    unreachable!()
}

fn control_benches(c: &mut Criterion) {
    let sc = scenario();
    let s = sample(&sc);
    let e = (s.reference.position - s.kinematics.position).norm();
    assert!(
        e > 1e-4 && e < 0.5,
        "a real but bounded tracking error: {e} m"
    );

    let mut group = c.benchmark_group("control_step");
    group.bench_function("smc_flatness", |b| {
        b.iter(|| {
            step(
                black_box(&s.params),
                black_box(&s.kinematics),
                black_box(&s.reference),
            )
        })
    });
    group.finish();

    let mut group = c.benchmark_group("control_node");
    group.bench_function("next_output", |b| {
        b.iter_batched(
            || s.node.clone(),
            |mut node| {
                node.push_state(0, black_box(s.state)).expect("vehicle 0");
                let out = node.next_output(0).expect("vehicle 0");
                assert!(out.is_some(), "the step is due and its input is there");
                (node, out)
            },
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // Shorter than criterion's 3 s + 5 s so that all the benches run in about 2 min.
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = control_benches
}
criterion_main!(benches);
