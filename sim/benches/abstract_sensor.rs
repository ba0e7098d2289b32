//! Abstract-sensor benchmark: one range query among five thesis-ch4-sized ellipsoids
//! (semi-axes 2–7 m), spacing 0.25 m, range d_sensing = 5 m, against a brute-force
//! baseline in the same run.
//!
//! - `abstract_sensor/query`: [`AbstractSensor::query`] (grid of cell = range, plus the
//!   exact nearest point of each obstacle in range through the world's BVH);
//! - `abstract_sensor/brute_force`: the same answer by testing every surface sample
//!   against the range and projecting onto every obstacle;
//! - `abstract_sensor/exact_nearest_only`: the exact part alone (the nearest point of
//!   each ellipsoid in range, [`World::obstacles_within`]);
//! - `abstract_sensor/build`: sampling the five surfaces and building the grid.
//!
//! Positions: 64 fixed points about 0.5–4.5 m off the surfaces, cycled through, so
//! every iteration is a query a vehicle near an obstacle could make.
//!
//! ```sh
//! cargo bench -p aviary-sim --bench abstract_sensor
//! cargo bench -p aviary-sim --bench abstract_sensor -- --test   # smoke: each once
//! ```

use std::hint::black_box;
use std::time::Duration;

use aviary_interfaces::math::Vec3;
use aviary_sim::world::{AbstractSensor, AbstractSensorParams, ObstacleShape, World};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

#[path = "common/ellipsoids.rs"]
mod ellipsoids;
use ellipsoids::world;

const PARAMS: AbstractSensorParams = AbstractSensorParams {
    range: 5.0,
    spacing: 0.25,
};

/// 64 positions about 0.5–4.5 m off the obstacles' surfaces (a fixed golden-ratio
/// sweep over the samples, stepped out away from the obstacle's centre).
fn positions(world: &World) -> Vec<Vec3> {
    let sensor = AbstractSensor::new(world, PARAMS).expect("valid params");
    let samples = sensor.samples();
    (0..64)
        .map(|i| {
            let f = i as f64 * 0.618_033_988_749_895;
            let s = samples[(f.fract() * samples.len() as f64) as usize];
            let owner = world.nearest(s).expect("non-empty").obstacle_index;
            let ObstacleShape::Ellipsoid { center, .. } = world.obstacles()[owner] else {
                unreachable!("the benchmark world holds ellipsoids only")
            };
            s + (s - center).normalize() * (0.5 + 4.0 * (f * 7.0).fract())
        })
        .collect()
}

fn brute_force(world: &World, samples: &[Vec3], p: Vec3, out: &mut Vec<Vec3>) -> usize {
    out.clear();
    let mut near = Vec::new();
    world.obstacles_within(p, PARAMS.range, &mut near);
    out.extend(near.iter().map(|n| n.point));
    let r2 = PARAMS.range * PARAMS.range;
    out.extend(samples.iter().filter(|s| (*s - p).norm_squared() <= r2));
    near.len()
}

fn sensor_benches(c: &mut Criterion) {
    let world = world();
    let sensor = AbstractSensor::new(&world, PARAMS).expect("valid params");
    let positions = positions(&world);
    let mut out = Vec::new();
    let seen: usize = positions
        .iter()
        .map(|p| {
            sensor.query(*p, &mut out);
            out.len()
        })
        .sum();
    println!(
        "abstract_sensor: {} samples, {:.0} points per query on average",
        sensor.samples().len(),
        seen as f64 / positions.len() as f64
    );

    let mut group = c.benchmark_group("abstract_sensor");
    group.throughput(Throughput::Elements(1));
    group.bench_function("query", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % positions.len();
            black_box(sensor.query(black_box(positions[k]), &mut out))
        })
    });
    group.bench_function("brute_force", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % positions.len();
            black_box(brute_force(
                &world,
                sensor.samples(),
                black_box(positions[k]),
                &mut out,
            ))
        })
    });
    group.bench_function("exact_nearest_only", |b| {
        let mut k = 0;
        let mut near = Vec::new();
        b.iter(|| {
            k = (k + 1) % positions.len();
            near.clear();
            world.obstacles_within(black_box(positions[k]), PARAMS.range, &mut near);
            black_box(near.len())
        })
    });
    // Building takes ~0.1 s: fewer samples.
    group.sample_size(10);
    group.bench_function("build", |b| {
        b.iter(|| AbstractSensor::new(black_box(&world), PARAMS).map(|s| s.samples().len()))
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = sensor_benches
}
criterion_main!(benches);
