//! Range-sensor benchmark: one [`Lidar::capture`] sweep and one
//! [`PlanarScanner::capture`] scan among five thesis-ch4-sized ellipsoids (the world of
//! `benches/abstract_sensor.rs`), with the depth camera's capture as the baseline in the
//! same run.
//!
//! - `range_sensors/lidar_16x360`: the default lidar (VLP-16-like, 5 760 rays, 30 m);
//! - `range_sensors/lidar_16x360_10m`: the same at the depth camera's 10 m range;
//! - `range_sensors/planar_181`: the default planar scanner (α0 = 90°, 181 rays, 5 m);
//! - `range_sensors/depth_camera_160x120`: the default depth camera (19 200 rays, 10 m),
//!   object-order [`DepthCamera::capture`], and `depth_camera_160x120_per_ray` its
//!   per-ray [`DepthCamera::capture_rays`] (the same ray path as the two sensors).
//!
//! Poses: three fixed points among the ellipsoids, each looking at the scene's middle,
//! cycled through. Hit counts and points per capture are printed at start.
//!
//! ```sh
//! cargo bench -p aviary-sim --bench range_sensors
//! cargo bench -p aviary-sim --bench range_sensors -- --test   # smoke: each once
//! ```

use std::hint::black_box;
use std::time::Duration;

use aviary_interfaces::math::{Pose, Quat, Vec3};
use aviary_sim::world::{
    DepthCamera, DepthCameraParams, Lidar, LidarParams, PlanarScanner, PlanarScannerParams, World,
};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::SeedableRng;
use rand_pcg::Pcg64;

#[path = "common/ellipsoids.rs"]
mod ellipsoids;
use ellipsoids::world;

/// Three sensor poses among the ellipsoids, level, each yawed towards the scene's
/// middle (5, 20, 9).
fn poses(world: &World) -> Vec<(&'static str, Pose)> {
    let middle = Vec3::new(5.0, 20.0, 9.0);
    [
        ("between", Vec3::new(5.0, 14.0, 11.0)),
        ("valley", Vec3::new(3.0, 24.0, 8.0)),
        ("flank", Vec3::new(12.0, 18.0, 9.0)),
    ]
    .into_iter()
    .map(|(name, p)| {
        let clearance = world.clearance(p, 0.0);
        assert!(clearance > 0.5, "{name}: clearance {clearance}");
        let to = middle - p;
        let yaw = to.y.atan2(to.x);
        let pose = Pose::from_parts(p.into(), Quat::from_euler_angles(0.0, 0.0, yaw));
        (name, pose)
    })
    .collect()
}

fn range_sensor_benches(c: &mut Criterion) {
    let world = world();
    let poses = poses(&world);
    let lidar = Lidar::new(LidarParams::default()).expect("valid lidar");
    let lidar_10m = Lidar::new(LidarParams {
        range_max: 10.0,
        ..LidarParams::default()
    })
    .expect("valid lidar");
    let scanner = PlanarScanner::new(PlanarScannerParams::default()).expect("valid scanner");
    let camera = DepthCamera::new(DepthCameraParams::default()).expect("valid camera");

    type Capture<'a> = Box<dyn Fn(&Pose, &mut Pcg64, &mut Vec<[f32; 3]>) + 'a>;
    let sensors: Vec<(&str, usize, Capture)> = vec![
        (
            "lidar_16x360",
            lidar.max_points(),
            Box::new(|p, r, o| lidar.capture(&world, p, r, o)),
        ),
        (
            "lidar_16x360_10m",
            lidar_10m.max_points(),
            Box::new(|p, r, o| lidar_10m.capture(&world, p, r, o)),
        ),
        (
            "planar_181",
            scanner.max_points(),
            Box::new(|p, r, o| scanner.capture(&world, p, r, o)),
        ),
        (
            "depth_camera_160x120",
            camera.ray_dirs().len(),
            Box::new(|p, r, o| camera.capture(&world, p, r, o)),
        ),
        (
            "depth_camera_160x120_per_ray",
            camera.ray_dirs().len(),
            Box::new(|p, r, o| camera.capture_rays(&world, p, r, o)),
        ),
    ];

    let mut out = Vec::new();
    eprintln!("range_sensors: points per capture (of rays) at poses between/valley/flank:");
    for (name, rays, capture) in &sensors {
        let counts: Vec<String> = poses
            .iter()
            .map(|(_, pose)| {
                out.clear();
                capture(pose, &mut Pcg64::seed_from_u64(0), &mut out);
                out.len().to_string()
            })
            .collect();
        eprintln!("  {name:<30} {} (of {rays})", counts.join(" / "));
    }

    let mut group = c.benchmark_group("range_sensors");
    group.throughput(Throughput::Elements(1));
    for (name, rays, capture) in &sensors {
        group.bench_function(*name, |b| {
            let mut rng = Pcg64::seed_from_u64(0);
            let mut points = Vec::with_capacity(*rays);
            let mut k = 0;
            b.iter(|| {
                k = (k + 1) % poses.len();
                points.clear();
                capture(black_box(&poses[k].1), &mut rng, &mut points);
                black_box(points.len())
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = range_sensor_benches
}
criterion_main!(benches);
