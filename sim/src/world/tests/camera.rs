//! The depth camera against analytic ranges.

use aviary_interfaces::math::{Pose, Quat, Vec3};

use super::rng;
use crate::world::{DepthCamera, DepthCameraParams, ObstacleShape, World};

fn camera(params: DepthCameraParams) -> DepthCamera {
    DepthCamera::new(params).expect("valid params")
}

fn sphere_world(center: Vec3, radius: f64) -> World {
    World::new(vec![ObstacleShape::Sphere { center, radius }]).expect("valid")
}

/// A thin box whose face x = `x_face` faces the origin, 200 m × 200 m.
fn wall_world(x_face: f64) -> World {
    World::new(vec![ObstacleShape::Box {
        center: Vec3::new(x_face + 0.05, 0.0, 0.0),
        half_extents: Vec3::new(0.05, 100.0, 100.0),
        yaw: 0.0,
    }])
    .expect("valid")
}

fn to_world(pose: &Pose, p: &[f32; 3]) -> Vec3 {
    pose * Vec3::new(p[0] as f64, p[1] as f64, p[2] as f64) + pose.translation.vector
}

fn range(p: &[f32; 3]) -> f64 {
    Vec3::new(p[0] as f64, p[1] as f64, p[2] as f64).norm()
}

/// f32 output: ~1e-7 relative per coordinate.
const F32_TOL: f64 = 1e-6;

#[test]
fn sphere_ranges_are_analytic() {
    // Odd resolution: the centre pixel's ray is the optical axis.
    let cam = camera(DepthCameraParams {
        width: 81,
        height: 61,
        ..Default::default()
    });
    let (d, r) = (5.0, 1.0);
    let center = Vec3::new(1.0, 2.0, 3.0);
    let pose = Pose::translation(center.x - d, center.y, center.z);
    let world = sphere_world(center, r);
    let mut out = Vec::new();
    cam.capture(&world, &pose, &mut rng(0), &mut out);
    assert!(out.len() > 100, "{} points", out.len());
    for p in &out {
        let on = (to_world(&pose, p) - center).norm() - r;
        assert!(on.abs() < F32_TOL, "point {on} m off the sphere");
    }
    let nearest = out.iter().map(range).fold(f64::INFINITY, f64::min);
    assert!(
        (nearest - (d - r)).abs() < F32_TOL,
        "{nearest} vs {}",
        d - r
    );
    let axis = out
        .iter()
        .find(|p| p[1] == 0.0 && p[2] == 0.0)
        .expect("centre ray");
    assert!((range(axis) - (d - r)).abs() < F32_TOL);
}

#[test]
fn wall_ranges_follow_the_pinhole_model() {
    let params = DepthCameraParams {
        width: 64,
        height: 48,
        ..Default::default()
    };
    let cam = camera(params);
    let wall = 3.0;
    let pose = Pose::translation(0.0, 0.0, 1.0);
    let mut out = Vec::new();
    cam.capture(&wall_world(wall), &pose, &mut rng(0), &mut out);
    assert_eq!(out.len(), 64 * 48, "the wall fills the view");
    let fx = 32.0 / (params.h_fov / 2.0).tan();
    let fy = 24.0 / (params.v_fov / 2.0).tan();
    for j in 0..48 {
        for i in 0..64 {
            let p = &out[j * 64 + i];
            assert!((to_world(&pose, p).x - wall).abs() < F32_TOL);
            // Independent pinhole direction through pixel (i, j).
            let dir = Vec3::new(
                1.0,
                -(i as f64 + 0.5 - 32.0) / fx,
                -(j as f64 + 0.5 - 24.0) / fy,
            )
            .normalize();
            let expected = wall / dir.x; // wall distance / cos(angle off axis)
            assert!((range(p) - expected).abs() < F32_TOL, "pixel ({i}, {j})");
            let got = Vec3::new(p[0] as f64, p[1] as f64, p[2] as f64) / range(p);
            assert!((got - dir).norm() < F32_TOL, "pixel ({i}, {j}) direction");
        }
    }
    // Row 0 is the top, column 0 the left (+y) edge; the FOV bounds the rays.
    assert!(out[0][1] > 0.0 && out[0][2] > 0.0);
    let left_edge = (out[24 * 64][1] as f64).atan2(out[24 * 64][0] as f64);
    let half_px = (params.h_fov / 2.0) - (31.5 / fx).atan();
    assert!(left_edge < params.h_fov / 2.0 && half_px > 0.0 && half_px < 0.02);
}

#[test]
fn range_noise_has_the_configured_std() {
    let noise_std = 0.05;
    let params = DepthCameraParams {
        width: 160,
        height: 120,
        noise_std,
        ..Default::default()
    };
    let cam = camera(params);
    let wall = 4.0;
    let world = wall_world(wall);
    let mut rng = rng(42);
    let mut out = Vec::new();
    let mut errors = Vec::new();
    for _ in 0..5 {
        out.clear();
        cam.capture(&world, &Pose::identity(), &mut rng, &mut out);
        assert_eq!(out.len(), cam.ray_dirs().len());
        for (p, d) in out.iter().zip(cam.ray_dirs()) {
            errors.push(range(p) - wall / d.x);
        }
    }
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    let std = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(mean.abs() < 4.0 * noise_std / n.sqrt(), "mean {mean}");
    assert!((std / noise_std - 1.0).abs() < 0.02, "std {std}");
}

#[test]
fn capture_is_deterministic_given_the_rng() {
    let cam = camera(DepthCameraParams {
        noise_std: 0.02,
        ..Default::default()
    });
    let world = wall_world(2.0);
    let shot = |seed| {
        let mut out = Vec::new();
        cam.capture(&world, &Pose::identity(), &mut rng(seed), &mut out);
        out
    };
    assert_eq!(shot(9), shot(9));
    assert_ne!(shot(9), shot(10));
}

#[test]
fn range_limits_are_respected() {
    let params = DepthCameraParams {
        width: 64,
        height: 48,
        range_min: 0.5,
        range_max: 4.0,
        noise_std: 0.05,
        ..Default::default()
    };
    let cam = camera(params);
    let mut out = Vec::new();
    // Beyond range_max: nothing.
    cam.capture(
        &sphere_world(Vec3::new(6.0, 0.0, 0.0), 1.5),
        &Pose::identity(),
        &mut rng(1),
        &mut out,
    );
    assert!(out.is_empty());
    // Closer than range_min: nothing.
    cam.capture(&wall_world(0.2), &Pose::identity(), &mut rng(1), &mut out);
    assert!(out.is_empty());
    // Oblique rays to a wall at 3.5 m exceed 4 m: only the central ones return.
    cam.capture(&wall_world(3.5), &Pose::identity(), &mut rng(1), &mut out);
    assert!(
        !out.is_empty() && out.len() < 64 * 48,
        "{} points",
        out.len()
    );
    assert!(out.iter().all(|p| (0.5..=4.0).contains(&range(p))));
    // Appends, never clears.
    let before = out.len();
    cam.capture(&wall_world(3.5), &Pose::identity(), &mut rng(1), &mut out);
    assert_eq!(out.len(), 2 * before);
    // A camera inside a solid sees nothing (range 0 < range_min).
    out.clear();
    cam.capture(
        &sphere_world(Vec3::zeros(), 1.0),
        &Pose::identity(),
        &mut rng(1),
        &mut out,
    );
    assert!(out.is_empty());
}

#[test]
fn sensor_pose_rotation_is_respected() {
    let cam = camera(DepthCameraParams {
        width: 161,
        height: 121,
        ..Default::default()
    });
    let bearing = 30f64.to_radians();
    let origin = Vec3::new(-2.0, 1.0, 0.5);
    let center = origin + 5.0 * Vec3::new(bearing.cos(), bearing.sin(), 0.0);
    let world = sphere_world(center, 0.5);
    // Bearing (left positive) and elevation of the closest returned point.
    let closest = |pose: &Pose| {
        let mut out = Vec::new();
        cam.capture(&world, pose, &mut rng(0), &mut out);
        for p in &out {
            assert!(((to_world(pose, p) - center).norm() - 0.5).abs() < F32_TOL);
        }
        let p = out
            .iter()
            .min_by(|a, b| range(a).total_cmp(&range(b)))
            .copied()
            .expect("sphere visible");
        (p[1].atan2(p[0]) as f64, (p[2] as f64 / range(&p)).asin())
    };
    let px = 87f64.to_radians() / 161.0; // ~ one pixel [rad]
    let yawed = |yaw: f64| Pose::from_parts(origin.into(), Quat::from_euler_angles(0.0, 0.0, yaw));
    let (b0, e0) = closest(&yawed(0.0));
    assert!((b0 - bearing).abs() < px && e0.abs() < px, "{b0} {e0}");
    let (b1, _) = closest(&yawed(bearing));
    assert!(b1.abs() < px, "facing it: {b1}");
    let (b2, _) = closest(&yawed(bearing + 0.4));
    assert!((b2 + 0.4).abs() < px, "now to the right: {b2}");
    // Pitched down by 10° (positive pitch about y turns x towards −z): the sphere
    // appears 10° above the optical axis.
    let pitched = Pose::from_parts(
        origin.into(),
        Quat::from_euler_angles(0.0, 10f64.to_radians(), bearing),
    );
    let (b3, e3) = closest(&pitched);
    assert!(
        b3.abs() < px && (e3 - 10f64.to_radians()).abs() < px,
        "{b3} {e3}"
    );
}
