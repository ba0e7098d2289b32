//! `Γ` (`avoidance_sign`) keeps its defining property, "`Γ i_n(τ)` points away from
//! `O_i`", checked against the ground-truth geometry of a sphere (and a cylinder):
//! a heading that hits turns out of the silhouette through the edge of `T_i`; a heading
//! that misses turns so that the miss widens; ch. 5's plane now takes the same Γ, and
//! the nearest-point rule it replaced did not.

use aviary_interfaces::math::{Rot3, Vec3};
use aviary_planning::{avoidance_sign, AvoidancePlane, PlaneOfAvoidance};

use super::ch4_world::{sphere_hit, sphere_tangent_towards};
use super::rng::Rng;

/// `a` rotated by `angle` [rad] about the unit `axis`.
fn rotated(a: &Vec3, axis: &Vec3, angle: f64) -> Vec3 {
    Rot3::from_axis_angle(
        &aviary_interfaces::math::nalgebra::Unit::new_normalize(*axis),
        angle,
    ) * a
}

/// Distance [m] between the sphere's centre and the ray `s + t a`, `t ≥ 0`, minus the
/// radius: the ray's clearance (negative when it enters the sphere).
fn ray_clearance(centre: &Vec3, radius: f64, s: &Vec3, a: &Vec3) -> f64 {
    let rel = centre - s;
    let t = rel.dot(a).max(0.0);
    (s + a * t - centre).norm() - radius
}

/// The plane, `Γ` and `Γ i_n(τ)` built by the ch. 4 law for a sphere seen from `s`.
fn away_direction(
    s: &Vec3,
    a: &Vec3,
    centre: &Vec3,
    radius: f64,
    t_i: &Vec3,
) -> (PlaneOfAvoidance, Vec3) {
    let nearest = centre + (s - centre).normalize() * radius;
    let hit = sphere_hit(centre, radius, s, a);
    let plane = PlaneOfAvoidance::at_switch(a, t_i, s, &nearest, hit);
    let away = plane.turn_direction(a) * plane.sign;
    (plane, away)
}

/// The rotation axis that turns `a` towards the unit `w` ⟂ `a`.
fn axis_towards(a: &Vec3, w: &Vec3) -> Vec3 {
    a.cross(w).normalize()
}

#[test]
fn hit_gives_plus_one_and_leaves_the_silhouette_through_the_tangent_edge() {
    let (centre, radius) = (Vec3::new(6.0, 0.5, 1.0), 2.0);
    let s = Vec3::zeros();
    let mut rng = Rng::new(7);
    // Headings inside the silhouette, tangents all round the cone (near and far edges).
    for _ in 0..200 {
        let target = centre + rng.vec(1.0) * (0.9 * radius / 3f64.sqrt());
        let a = (target - s).normalize();
        assert!(sphere_hit(&centre, radius, &s, &a));
        let t_i = sphere_tangent_towards(&centre, radius, &s, &rng.unit());
        let (plane, away) = away_direction(&s, &a, &centre, radius, &t_i);
        assert_eq!(plane.sign, 1.0);
        assert!(away.dot(&t_i) > 0.0);
        // Turning towards Γ i_n stays inside the silhouette up to T_i's angle, then clears.
        let axis = axis_towards(&a, &away);
        let edge = a.dot(&t_i).clamp(-1.0, 1.0).acos();
        for k in 1..20 {
            let inside = rotated(&a, &axis, edge * f64::from(k) / 20.0 - 1e-6);
            assert!(sphere_hit(&centre, radius, &s, &inside), "k {k}");
        }
        let past = rotated(&a, &axis, edge + 1e-6);
        assert!(!sphere_hit(&centre, radius, &s, &past));
        assert!((rotated(&a, &axis, edge) - t_i).norm() < 1e-9);
    }
}

#[test]
fn miss_turns_away_with_the_tangent_on_the_near_or_the_far_side() {
    let (centre, radius) = (Vec3::new(6.0, 0.0, 0.0), 1.5);
    let s = Vec3::zeros();
    let mut rng = Rng::new(8);
    for _ in 0..200 {
        // A heading that misses the sphere but still closes on it (obstacle ahead).
        let u = rng.unit();
        let side = (u - Vec3::x() * u.x).normalize();
        let a = (Vec3::x() * 6.0 + side * rng.uniform(2.0, 5.0)).normalize();
        assert!(!sphere_hit(&centre, radius, &s, &a));
        let a_perp = {
            let axis = (centre - s).normalize();
            (a - axis * axis.dot(&a)).normalize()
        };
        let near = sphere_tangent_towards(&centre, radius, &s, &a_perp);
        let far = sphere_tangent_towards(&centre, radius, &s, &-a_perp);
        let oblique = sphere_tangent_towards(&centre, radius, &s, &rng.unit());
        for (t_i, label) in [(near, "near"), (far, "far"), (oblique, "random")] {
            let (plane, away) = away_direction(&s, &a, &centre, radius, &t_i);
            let before = ray_clearance(&centre, radius, &s, &a);
            let turned = rotated(&a, &axis_towards(&a, &away), 1e-3);
            let after = ray_clearance(&centre, radius, &s, &turned);
            assert!(after > before, "{label}: clearance {before} → {after}");
            if label != "random" {
                // With a tangent, i_n(τ) points at the obstacle: the printed Γ = −1.
                assert_eq!(plane.sign, -1.0, "{label}");
            }
        }
    }
}

#[test]
fn miss_with_i_n_already_away_gives_plus_one() {
    // A safe direction that already turns away from an obstacle beside the course: the
    // printed "Γ = −1 otherwise" would turn into it.
    let s = Vec3::zeros();
    let a = Vec3::x();
    let (centre, radius) = (Vec3::new(5.0, -2.0, 0.0), 1.0);
    assert!(!sphere_hit(&centre, radius, &s, &a));
    let nearest = centre + (s - centre).normalize() * radius;
    let plane = PlaneOfAvoidance::at_switch(&a, &Vec3::new(1.0, 1.0, 0.0), &s, &nearest, false);
    assert_eq!(plane.sign, 1.0);
    let away = plane.turn_direction(&a) * plane.sign;
    let turned = rotated(&a, &axis_towards(&a, &away), 1e-3);
    assert!(ray_clearance(&centre, radius, &s, &turned) > ray_clearance(&centre, radius, &s, &a));
}

/// Clearance [m] of the horizontal ray `s + t a` from a vertical cylinder (axis through
/// `axis_xy`, radius `r`).
fn cylinder_ray_clearance(axis_xy: &Vec3, r: f64, s: &Vec3, a: &Vec3) -> f64 {
    let flat = |v: &Vec3| Vec3::new(v.x, v.y, 0.0);
    let (s, a, c) = (flat(s), flat(a).normalize(), flat(axis_xy));
    let t = (c - s).dot(&a).max(0.0);
    (s + a * t - c).norm() - r
}

#[test]
fn ch5_gamma_turns_away_from_a_cylinder_the_heading_misses() {
    // Flying +x at 1 m; a vertical cylinder of radius 0.5 m with its axis at (3, −1.2):
    // the heading passes 0.7 m beside it. The safe direction i_T = −y points at it.
    let s = Vec3::new(0.0, 0.0, 1.0);
    let a = Vec3::x();
    let (axis, r) = (Vec3::new(3.0, -1.2, 0.0), 0.5);
    let to_axis = Vec3::new(axis.x - s.x, axis.y - s.y, 0.0);
    let nearest = s + to_axis * (1.0 - r / to_axis.norm());
    let i_t = -Vec3::y();
    let before = cylinder_ray_clearance(&axis, r, &s, &a);
    assert!(before > 0.0, "the heading misses");
    let clearance_after = |away: Vec3| {
        let turned = rotated(&a, &axis_towards(&a, &away), 1e-3);
        cylinder_ray_clearance(&axis, r, &s, &turned)
    };
    // The nearest point is ahead, (q − p_r)·s_r > 0: the rule this replaced,
    // Γ = sign((q − p_r)·s_r), gave +1 and Γ i_n = −y turned into the cylinder.
    assert!((nearest - s).dot(&a) > 0.0);
    let ch5 = AvoidancePlane::at_switch(&a, &i_t, &s, &nearest, false);
    let away = ch5.turn_direction(&a) * ch5.direction_sign;
    assert_eq!(ch5.direction_sign, -1.0);
    assert!(
        clearance_after(away) > before,
        "ch5 Γ i_n must widen the miss"
    );
    // And it is ch. 4's Γ.
    let i_n = ch5.turn_direction(&a);
    assert_eq!(
        avoidance_sign(false, &i_n, &s, &nearest),
        ch5.direction_sign
    );
}

#[test]
fn ch5_planner_passes_a_sphere_beside_the_course_on_its_own_side() {
    // The course START → GOAL passes 0.35 m from a sphere's surface (< d₀ = 0.5 m, so R1
    // fires), the heading ray misses it, and the fixed i_T points at it. Γ = −1 turns
    // the reference away: it stays on its side (y > 0 − 1 mm), keeps d₀ − 5 cm and
    // flies 1 % more than the straight line. The replaced Γ = +1 turned it towards the
    // sphere and round its far side (y down to −1.89 m, 8.2 m flown).
    use super::sphere::{simulate, Sphere, GOAL, START};
    use aviary_planning::Ch5Params;
    let params = Ch5Params::default();
    let sphere = Sphere {
        centre: Vec3::new(3.0, -0.85, 1.0),
        radius: 0.5,
    };
    let run = simulate(&params, &sphere, -Vec3::y(), 3, 0.01, 30.0);
    assert!(!run.switches.is_empty(), "R1 must fire");
    let min_y = run
        .outputs
        .iter()
        .map(|o| o.position.y)
        .fold(f64::INFINITY, f64::min);
    let flown: f64 = run
        .outputs
        .windows(2)
        .map(|w| (w[1].position - w[0].position).norm())
        .sum();
    assert!(min_y > -1e-3, "crossed to the far side: y = {min_y}");
    assert!(
        run.min_surface_distance >= params.d0 - 0.05,
        "clearance {}",
        run.min_surface_distance
    );
    assert!(flown < 1.02 * (GOAL - START).norm(), "flew {flown} m");
    assert!((run.state.reference.position - GOAL).norm() < 0.05);
}
