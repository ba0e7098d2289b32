//! Geometric safe direction i_T and its override.

use aviary_interfaces::math::Vec3;
use aviary_sensing::{SensingParams, SensingState};

use super::camera::{look, Sphere};

const P: Vec3 = Vec3::new(0.0, 0.0, 1.0);

fn i_t(centre: Vec3, goal: Vec3, params: &SensingParams) -> Vec3 {
    let s = Sphere {
        centre,
        radius: 0.5,
    };
    let mut state = SensingState::default();
    let out = look(&mut state, params, &[&s], P, Vec3::zeros(), goal, 0.0);
    assert!(out.obstacle_seen);
    let i_t = out.safe_direction;
    assert!((i_t.norm() - 1.0).abs() < 1e-12, "unit: {}", i_t.norm());
    assert!(
        i_t.dot(&(goal - P).normalize()).abs() < 1e-12,
        "⟂ goal direction"
    );
    i_t
}

#[test]
fn geometric_safe_direction_points_to_the_nearer_free_edge() {
    let params = SensingParams::default();
    let goal = Vec3::new(6.0, 0.0, 1.0);
    // Sphere offset to the right (−y): pass on the left.
    let left = i_t(Vec3::new(3.0, -0.3, 1.0), goal, &params);
    assert!(left.dot(&Vec3::y()) > 0.95, "{left:?}");
    // Offset to the left: pass on the right.
    let right = i_t(Vec3::new(3.0, 0.3, 1.0), goal, &params);
    assert!(right.dot(&-Vec3::y()) > 0.95, "{right:?}");
    // Offset upwards: pass below.
    let below = i_t(Vec3::new(3.0, 0.0, 1.3), goal, &params);
    assert!(below.dot(&-Vec3::z()) > 0.95, "{below:?}");
}

#[test]
fn symmetric_obstacle_is_passed_on_the_left() {
    // Dead ahead: every side ties up to sampling noise; horizontal-left wins.
    let i_t = i_t(
        Vec3::new(3.0, 0.0, 1.0),
        Vec3::new(6.0, 0.0, 1.0),
        &SensingParams::default(),
    );
    assert!((i_t - Vec3::y()).norm() < 1e-9, "{i_t:?}");
}

#[test]
fn geometric_safe_direction_is_perpendicular_to_an_oblique_goal() {
    let params = SensingParams::default();
    let goal = Vec3::new(6.0, 1.5, 2.0);
    let dir = (goal - P).normalize();
    // Sphere on the goal line, shifted 0.3 m to the right of it (horizontal).
    let right_of_line = Vec3::z().cross(&dir).normalize() * -0.3;
    let i_t = i_t(P + dir * 3.0 + right_of_line, goal, &params);
    assert!(i_t.dot(&-right_of_line.normalize()) > 0.95, "{i_t:?}");
}

#[test]
fn override_is_returned_normalised() {
    let mut params = SensingParams::default();
    params.safe_direction.override_direction = Some(Vec3::new(0.0, 2.0, -1.0));
    let s = Sphere {
        centre: Vec3::new(3.0, 0.0, 1.0),
        radius: 0.5,
    };
    let mut state = SensingState::default();
    let out = look(
        &mut state,
        &params,
        &[&s],
        P,
        Vec3::zeros(),
        Vec3::new(6.0, 0.0, 1.0),
        0.0,
    );
    assert!((out.safe_direction - Vec3::new(0.0, 2.0, -1.0) / 5f64.sqrt()).norm() < 1e-15);
}
