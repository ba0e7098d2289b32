use std::time::Instant;
use aviary_interfaces::math::{Pose, Quat, Vec3};
use super::rng;
use crate::world::{DepthCamera, DepthCameraParams, ObstacleShape, World};

fn scene() -> World {
    World::new(vec![
        ObstacleShape::Sphere { center: Vec3::new(3.0, 1.2, 0.0), radius: 1.0 },
        ObstacleShape::Box { center: Vec3::new(4.0, -1.8, 0.0), half_extents: Vec3::new(0.5, 1.5, 2.5), yaw: 0.4 },
        ObstacleShape::Cylinder { center: Vec3::new(3.5, 0.0, 0.0), radius: 0.6, half_height: 2.0 },
    ]).unwrap()
}

#[test]
fn perf_rays_per_second() {
    let world = scene();
    for (w, h, noise) in [(160u32, 120u32, 0.0), (160, 120, 0.01), (640, 480, 0.0)] {
        let cam = DepthCamera::new(DepthCameraParams { width: w, height: h, noise_std: noise, ..Default::default() }).unwrap();
        let mut out = Vec::new();
        let mut r = rng(1);
        let frames = if w == 160 { 2000 } else { 200 };
        let t0 = Instant::now();
        let mut pts = 0;
        for k in 0..frames {
            out.clear();
            let yaw = 0.1 * (0.01 * k as f64).sin();
            let pose = Pose::from_parts(Vec3::zeros().into(), Quat::from_euler_angles(0.0, 0.0, yaw));
            cam.capture(&world, &pose, &mut r, &mut out);
            pts += out.len();
        }
        let dt = t0.elapsed().as_secs_f64();
        let rays = (w * h) as f64 * frames as f64;
        println!("{w}x{h} noise {noise}: {:.2} Mrays/s, {:.3} ms/frame, hit fraction {:.2}", rays / dt / 1e6, dt / frames as f64 * 1e3, pts as f64 / rays);
    }
}
