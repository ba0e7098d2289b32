//! Nearest point and d from synthetic clouds; sensor → world transform; empty clouds.

use aviary_interfaces::math::Vec3;
use aviary_sensing::{perceive, CloudInput, Perception, SensingParams, SensingState};

use super::camera::{cloud, look, pose, Sphere};

const GOAL: Vec3 = Vec3::new(6.0, 0.0, 1.0);

#[test]
fn nearest_distance_of_a_sphere_cloud_matches_the_analytic_value() {
    let sphere = Sphere {
        centre: Vec3::new(3.0, 0.4, 1.2),
        radius: 0.5,
    };
    let p = Vec3::new(0.0, 0.0, 1.0);
    let mut state = SensingState::default();
    let out = look(
        &mut state,
        &SensingParams::default(),
        &[&sphere],
        p,
        Vec3::zeros(),
        GOAL,
        0.0,
    );
    assert!(out.obstacle_seen && out.cloud_points > 100);
    let analytic = sphere.distance(&p);
    assert!(
        (out.d - analytic).abs() < 2e-3,
        "d = {} vs {analytic}",
        out.d
    );
    assert!((out.nearest_point - sphere.nearest(&p)).norm() < 0.02);
    assert!(
        out.d >= analytic - 1e-5,
        "no sample is closer than the surface"
    );
}

#[test]
fn heading_intersects_follows_the_velocity_through_the_sensed_sphere() {
    // Camera looking +x from 1 m up; the sphere ahead, 0.3 m left of the axis. Moving
    // along +x the ray passes 0.2 m inside its silhouette; moving 20° to the right it
    // misses by ≈ 0.65 m; hovering, the optical axis is the heading.
    let sphere = Sphere {
        centre: Vec3::new(3.0, 0.3, 1.0),
        radius: 0.5,
    };
    let p = Vec3::new(0.0, 0.0, 1.0);
    let seen = |velocity: Vec3| {
        look(
            &mut SensingState::default(),
            &SensingParams::default(),
            &[&sphere],
            p,
            velocity,
            GOAL,
            0.0,
        )
    };
    assert!(seen(Vec3::new(0.5, 0.0, 0.0)).heading_intersects);
    let right = Vec3::new(20f64.to_radians().cos(), -20f64.to_radians().sin(), 0.0);
    let out = seen(right * 0.5);
    assert!(out.obstacle_seen && !out.heading_intersects);
    assert!(seen(Vec3::zeros()).heading_intersects);
}

#[test]
fn sensor_to_world_transform_is_respected() {
    // Sensor yawed +120°, pitched 15° nose-down, mounted 0.1 m ahead of the vehicle
    // centre; the sphere sits in front of it in the world.
    let p = Vec3::new(1.0, -2.0, 3.0);
    let (yaw, pitch) = (120f64.to_radians(), 15f64.to_radians());
    let sensor_pose = pose(p, yaw, pitch);
    let sensor_pose = aviary_interfaces::math::Pose::from_parts(
        (p + sensor_pose.rotation * Vec3::new(0.1, 0.0, 0.0)).into(),
        sensor_pose.rotation,
    );
    let forward = sensor_pose.rotation * Vec3::x();
    let sphere = Sphere {
        centre: p + forward * 2.5,
        radius: 0.4,
    };
    let points = cloud(&sensor_pose, &[&sphere], 160, 100);
    let mut state = SensingState::default();
    let out = perceive(
        &mut state,
        &SensingParams::default(),
        &CloudInput {
            points: &points,
            sensor_pose,
            vehicle_position: p,
            vehicle_velocity: Vec3::zeros(),
            goal: p + forward * 6.0,
            stamp: 0.0,
        },
    );
    assert!((out.d - sphere.distance(&p)).abs() < 2e-3, "d = {}", out.d);
    assert!(
        (out.nearest_point - sphere.nearest(&p)).norm() < 0.02,
        "{:?}",
        out.nearest_point
    );
}

fn assert_none(out: &Perception) {
    assert!(!out.obstacle_seen);
    assert_eq!(out.d, f64::INFINITY);
    assert_eq!(out.d_dot, 0.0);
    assert_eq!(out.safe_direction, Vec3::zeros());
    let all = [out.d, out.d_dot]
        .into_iter()
        .chain(out.nearest_point.iter().copied())
        .chain(out.safe_direction.iter().copied());
    assert!(all.into_iter().all(|x| !x.is_nan()));
}

#[test]
fn empty_or_invalid_cloud_reports_no_obstacle_without_nan() {
    let params = SensingParams::default();
    let mut state = SensingState::default();
    let input = |points: &'static [[f32; 3]], position: Vec3| CloudInput {
        points,
        sensor_pose: pose(Vec3::new(0.0, 0.0, 1.0), 0.0, 0.0),
        vehicle_position: position,
        vehicle_velocity: Vec3::new(0.5, 0.0, 0.0),
        goal: GOAL,
        stamp: 0.0,
    };
    let p = Vec3::new(0.0, 0.0, 1.0);
    assert_none(&perceive(&mut state, &params, &input(&[], p)));
    static INVALID: [[f32; 3]; 3] = [
        [f32::NAN, 0.0, 0.0],
        [f32::INFINITY, 1.0, 0.0],
        [0.01, 0.0, 0.0],
    ];
    let out = perceive(&mut state, &params, &input(&INVALID, p));
    assert_none(&out);
    assert_eq!(out.cloud_points, 0);
    static ONE: [[f32; 3]; 1] = [[2.0, 0.0, 0.0]];
    assert_none(&perceive(
        &mut state,
        &params,
        &input(&ONE, Vec3::new(f64::NAN, 0.0, 1.0)),
    ));
}

#[test]
fn perceive_is_reproducible() {
    let sphere = Sphere {
        centre: Vec3::new(3.0, -0.2, 1.0),
        radius: 0.5,
    };
    let params = SensingParams::default();
    let mut a = SensingState::default();
    let _ = look(
        &mut a,
        &params,
        &[&sphere],
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::x() * 0.5,
        GOAL,
        0.0,
    );
    let mut b = a.clone();
    let p = Vec3::new(0.1, 0.0, 1.0);
    let oa = look(&mut a, &params, &[&sphere], p, Vec3::x() * 0.5, GOAL, 0.2);
    let ob = look(&mut b, &params, &[&sphere], p, Vec3::x() * 0.5, GOAL, 0.2);
    assert_eq!(oa, ob);
    assert_eq!(a, b);
}
