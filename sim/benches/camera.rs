//! Depth-camera benchmark (issue 4 §3): time per [`DepthCamera::capture`] (→ ms/frame)
//! and rays/s on one core, at 160×120 and 424×240 (87°×58° FOV, 10 m range, no noise).
//!
//! Scene (`common/scene.rs`, the same every run): 200 spheres, yawed boxes and
//! z-cylinders scattered around a 20 096-triangle tunnel tube, seen from three fixed
//! poses (`field`, `tunnel`, `mouth`). Each resolution is measured on three worlds:
//! `full` (primitives + tunnel), `primitives` (the 200 primitives alone) and `tunnel`
//! (the mesh alone), so the per-shape-class cost can be read off. A rays/s figure
//! counts every pixel's ray, hit or miss (the hit fractions are printed at start).
//!
//! `capture` (object-order, the sim's) is the measured path; `full-per-ray` is the
//! baseline in the same run, `capture_rays` (each pixel's ray cast through the BVHs on
//! its own: the same cloud, bit for bit). `camera_dense_160x120` renders the tunnel
//! alone at 25× the triangles (502,400, far more than pixels), both ways.
//!
//! ```sh
//! cargo bench -p aviary-sim --bench camera                  # full run (~1 min)
//! cargo bench -p aviary-sim --bench camera -- 424x240/full  # a filter
//! cargo bench -p aviary-sim --bench camera -- --test        # smoke: each once
//! ```

use std::hint::black_box;
use std::time::Duration;

use aviary_sim::world::{DepthCamera, DepthCameraParams, World};
use criterion::{criterion_group, criterion_main, Criterion, SamplingMode, Throughput};
use rand::SeedableRng;
use rand_pcg::Pcg64;

#[path = "common/scene.rs"]
mod scene;

/// Benchmarked resolutions [px].
const RESOLUTIONS: [(u32, u32); 2] = [(160, 120), (424, 240)];

fn camera(width: u32, height: u32) -> DepthCamera {
    DepthCamera::new(DepthCameraParams {
        width,
        height,
        ..DepthCameraParams::default()
    })
    .expect("valid camera")
}

fn capture_benches(c: &mut Criterion) {
    let scene = scene::Scene::new();
    let worlds: [(&str, World); 3] = [
        ("full", scene.full()),
        ("primitives", scene.primitives_only()),
        ("tunnel", scene.tunnel_only()),
    ];
    eprintln!(
        "camera bench scene: {} primitives, tunnel of {} triangles; hit fraction per \
         world/pose at 160x120:",
        scene.primitives.len(),
        scene.tunnel_triangles()
    );
    let probe = camera(160, 120);
    let mut out = Vec::new();
    for (name, world) in &worlds {
        let fractions: Vec<String> = scene
            .poses
            .iter()
            .map(|(pose_name, pose)| {
                out.clear();
                probe.capture(world, pose, &mut Pcg64::seed_from_u64(0), &mut out);
                let f = out.len() as f64 / probe.ray_dirs().len() as f64;
                format!("{pose_name} {:.0}%", 100.0 * f)
            })
            .collect();
        eprintln!("  {name:<10} {}", fractions.join(", "));
    }

    for (width, height) in RESOLUTIONS {
        let cam = camera(width, height);
        let rays = cam.ray_dirs().len();
        let mut group = c.benchmark_group(format!("camera_{width}x{height}"));
        group.throughput(Throughput::Elements(rays as u64));
        // A 424×240 frame takes tens of ms: flat sampling keeps the run short.
        group.sampling_mode(SamplingMode::Flat);
        for (world_name, world) in &worlds {
            for (pose_name, pose) in &scene.poses {
                group.bench_function(format!("{world_name}/{pose_name}"), |b| {
                    let mut rng = Pcg64::seed_from_u64(0);
                    let mut points = Vec::with_capacity(rays);
                    b.iter(|| {
                        points.clear();
                        cam.capture(black_box(world), black_box(pose), &mut rng, &mut points);
                        black_box(points.len())
                    })
                });
            }
        }
        // The baseline, in the same run: every pixel's ray cast on its own.
        let (world_name, world) = &worlds[0];
        for (pose_name, pose) in &scene.poses {
            group.bench_function(format!("{world_name}-per-ray/{pose_name}"), |b| {
                let mut rng = Pcg64::seed_from_u64(0);
                let mut points = Vec::with_capacity(rays);
                b.iter(|| {
                    points.clear();
                    cam.capture_rays(black_box(world), black_box(pose), &mut rng, &mut points);
                    black_box(points.len())
                })
            });
        }
        group.finish();
    }
}

/// The object-order capture where it is weakest: the same tunnel at 25× the
/// triangles (502,400), far more triangles than pixels, against the per-ray capture.
fn dense_mesh_benches(c: &mut Criterion) {
    let scene = scene::Scene::new();
    let world = World::new(vec![scene::dense_tunnel(DENSE_FACTOR)]).expect("valid dense tunnel");
    let cam = camera(160, 120);
    let rays = cam.ray_dirs().len();
    let mut group = c.benchmark_group("camera_dense_160x120");
    group.throughput(Throughput::Elements(rays as u64));
    group.sampling_mode(SamplingMode::Flat);
    for (pose_name, pose) in &scene.poses {
        for (method, per_ray) in [("tunnel", false), ("tunnel-per-ray", true)] {
            group.bench_function(format!("{method}/{pose_name}"), |b| {
                let mut rng = Pcg64::seed_from_u64(0);
                let mut points = Vec::with_capacity(rays);
                b.iter(|| {
                    points.clear();
                    if per_ray {
                        cam.capture_rays(black_box(&world), pose, &mut rng, &mut points);
                    } else {
                        cam.capture(black_box(&world), pose, &mut rng, &mut points);
                    }
                    black_box(points.len())
                })
            });
        }
    }
    group.finish();
}

/// Tessellation factor of the dense tunnel (along and around: factor² × triangles).
const DENSE_FACTOR: usize = 5;

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = capture_benches, dense_mesh_benches
}
criterion_main!(benches);
