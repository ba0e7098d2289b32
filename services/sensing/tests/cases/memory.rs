//! The memory keeps d known while the obstacle is out of the field of view, and forgets.

use aviary_interfaces::math::Vec3;
use aviary_sensing::{SensingParams, SensingState};

use super::camera::{look, Sphere};

const GOAL: Vec3 = Vec3::new(6.0, 0.0, 1.0);

fn sphere() -> Sphere {
    Sphere {
        centre: Vec3::new(3.0, 0.0, 1.0),
        radius: 0.5,
    }
}

/// Approach along x at 0.5 m/s, 30 Hz, until x = 1.5 (the sphere in view throughout).
fn approach(state: &mut SensingState, params: &SensingParams) -> f64 {
    let s = sphere();
    let mut t = 0.0;
    while t * 0.5 < 1.5 {
        let out = look(
            state,
            params,
            &[&s],
            Vec3::new(0.5 * t, 0.0, 1.0),
            Vec3::x() * 0.5,
            GOAL,
            t,
        );
        assert!(out.cloud_points > 0);
        t += 1.0 / 30.0;
    }
    t
}

#[test]
fn memory_retains_points_out_of_view_and_forgets_after_the_horizon() {
    let params = SensingParams::default();
    let s = sphere();
    let mut state = SensingState::default();
    let t = approach(&mut state, &params);
    // Beside the sphere, the camera (yaw 0, facing +x) no longer sees it.
    let beside = Vec3::new(3.0, 1.0, 1.0);
    let out = look(
        &mut state,
        &params,
        &[&s],
        beside,
        Vec3::x() * 0.5,
        GOAL,
        t + 1.0,
    );
    assert_eq!(out.cloud_points, 0, "out of the field of view");
    assert!(out.obstacle_seen && out.remembered_points > 0);
    // The memory only holds the cap seen on the approach (the limb pixels reach ≈ 75° from
    // the approach axis, the true nearest point is at 90°): d is known, slightly high.
    let truth = s.distance(&beside);
    assert!(
        out.d >= truth - 1e-6 && out.d < truth + 0.06,
        "d = {} vs {truth}",
        out.d
    );
    assert!(out.d.is_finite() && out.d_dot.is_finite());
    // Still remembered just inside the horizon of the last sighting, forgotten after.
    let last_seen = t - 1.0 / 30.0;
    let h = params.memory.horizon;
    let out = look(
        &mut state,
        &params,
        &[&s],
        beside,
        Vec3::zeros(),
        GOAL,
        last_seen + h - 0.01,
    );
    assert!(out.obstacle_seen);
    let out = look(
        &mut state,
        &params,
        &[&s],
        beside,
        Vec3::zeros(),
        GOAL,
        last_seen + h + 0.01,
    );
    assert!(!out.obstacle_seen && out.d == f64::INFINITY);
}

#[test]
fn memory_forgets_beyond_its_radius_and_can_be_disabled() {
    let params = SensingParams::default();
    let s = sphere();
    let mut state = SensingState::default();
    let t = approach(&mut state, &params);
    // Looking away, 5 m from the sphere: beyond the 4 m radius.
    let far = Vec3::new(3.0, 5.5, 1.0);
    let out = look(
        &mut state,
        &params,
        &[&s],
        far,
        Vec3::zeros(),
        GOAL,
        t + 0.5,
    );
    assert!(!out.obstacle_seen && out.remembered_points == 0);
    // Horizon 0: nothing is remembered, the obstacle is lost as soon as it leaves the view.
    let mut no_memory = params;
    no_memory.memory.horizon = 0.0;
    let mut state = SensingState::default();
    let t = approach(&mut state, &no_memory);
    let out = look(
        &mut state,
        &no_memory,
        &[&s],
        Vec3::new(3.0, 1.0, 1.0),
        Vec3::zeros(),
        GOAL,
        t,
    );
    assert!(!out.obstacle_seen);
}
