//! Physics benchmark (issue 4 §3): the simulator's per-frame vehicle update at 1 kHz
//! (dt = 1 ms) for 1, 10 and 100 vehicles, reported as vehicle steps/s.
//!
//! - `physics_step/N`: [`SimVehicle::step`] for each of N vehicles, i.e. what the sim
//!   loop integrates per frame: the onboard geometric attitude controller, the X mixer
//!   (with rotor limits) and one RK4 step of the rigid body with four lagged rotors.
//! - `physics_frame/N`: the same plus [`SimVehicle::update_contact`] (the clearance
//!   query against the world the sim also runs every frame), on the default
//!   scenario's world.
//!
//! Inputs: the vehicle of `sim/scenarios/default.toml` (research_1kg preset), N copies
//! spread 2 m apart, each holding its own tilted setpoint (roll/pitch up to ±8°, yaw
//! varied, thrust for level flight) from a slightly spinning start, so the controller
//! and mixer do real work. Every 1000 frames (1 s of flight) the vehicles are put back
//! at their start so the states stay in the flight envelope however long criterion
//! runs; the reset copies one 136-byte state per vehicle every 1000 frames.
//!
//! ```sh
//! cargo bench -p aviary-sim --bench physics
//! cargo bench -p aviary-sim --bench physics -- --test   # smoke: each once
//! ```

use std::hint::black_box;
use std::time::Duration;

use aviary_interfaces::math::{Quat, Vec3};
use aviary_interfaces::scenario::Scenario;
use aviary_sim::dynamics::{AttitudeSetpoint, QuadrotorState};
use aviary_sim::models::QuadrotorModel;
use aviary_sim::scene::world_from_config;
use aviary_sim::vehicle::SimVehicle;
use aviary_sim::world::World;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

/// Physics step [s] (the default scenario's 1 kHz).
const DT: f64 = 1e-3;
/// Frames between resets to the start states.
const RESET_FRAMES: u32 = 1000;
/// Vehicle counts.
const FLEETS: [usize; 3] = [1, 10, 100];

fn scenario() -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/default.toml");
    Scenario::from_file(path).expect("the shipped default scenario is valid")
}

/// The quadrotor of a bench vehicle.
fn quad(v: &mut SimVehicle) -> &mut QuadrotorModel {
    v.model
        .as_any_mut()
        .downcast_mut::<QuadrotorModel>()
        .expect("a quadrotor")
}

/// N vehicles and their start states.
struct Fleet {
    vehicles: Vec<SimVehicle>,
    starts: Vec<QuadrotorState>,
    frames: u32,
}

impl Fleet {
    fn new(sc: &Scenario, n: usize) -> Fleet {
        let mut cfg = sc.vehicles[0].clone();
        let mut vehicles: Vec<SimVehicle> = (0..n)
            .map(|i| {
                let k = i as f64;
                cfg.start = [2.0 * (i % 10) as f64, 2.0 * (i / 10) as f64, 2.0];
                let mut q = QuadrotorModel::new(&cfg);
                q.state.angular_velocity = Vec3::new(0.3, -0.2, 0.1) * (1.0 + 0.1 * k);
                let roll = 8f64.to_radians() * (0.7 * k).sin();
                let pitch = 8f64.to_radians() * (1.3 * k).cos();
                let yaw = 0.5 * k;
                let thrust = q.params.mass * q.params.gravity / (roll.cos() * pitch.cos());
                q.setpoint =
                    AttitudeSetpoint::new(thrust, Quat::from_euler_angles(roll, pitch, yaw));
                let goal = Vec3::from(cfg.goal);
                SimVehicle::from_parts(i as u32, &cfg.name, Box::new(q), vec![], goal, sc.seed)
            })
            .collect();
        let starts = vehicles.iter_mut().map(|v| quad(v).state).collect();
        Fleet {
            vehicles,
            starts,
            frames: 0,
        }
    }

    fn reset_if_due(&mut self) {
        self.frames += 1;
        if self.frames == RESET_FRAMES {
            self.frames = 0;
            for (v, s) in self.vehicles.iter_mut().zip(&self.starts) {
                quad(v).state = *s;
            }
        }
    }

    /// One frame of physics for every vehicle.
    fn step(&mut self) {
        self.reset_if_due();
        for v in &mut self.vehicles {
            v.step(black_box(DT)).expect("valid step");
        }
    }

    /// One frame of physics and the contact check for every vehicle.
    fn frame(&mut self, world: &World) {
        self.reset_if_due();
        for v in &mut self.vehicles {
            v.step(black_box(DT)).expect("valid step");
            black_box(v.update_contact(world));
        }
    }
}

fn physics_benches(c: &mut Criterion) {
    let sc = scenario();
    let world = world_from_config(&sc.world).expect("valid world");

    let mut group = c.benchmark_group("physics_step");
    for n in FLEETS {
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(BenchmarkId::from_parameter(n), |b| {
            let mut fleet = Fleet::new(&sc, n);
            b.iter(|| fleet.step())
        });
    }
    group.finish();

    let mut group = c.benchmark_group("physics_frame");
    for n in FLEETS {
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(BenchmarkId::from_parameter(n), |b| {
            let mut fleet = Fleet::new(&sc, n);
            b.iter(|| fleet.frame(&world))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    // Shorter than criterion's 3 s + 5 s so that all the benches run in about 2 min.
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = physics_benches
}
criterion_main!(benches);
