//! Thesis ch. 4, second scenario (`fig:ch4:simMultiple1`–`3`): five ellipsoids of
//! different sizes between s₀ = [15, 5, 7] and G = [−10, 35, 14], `T_i` from eq.
//! `equ:ch4:optProblem`. The thesis does not give the layout; this one puts three
//! ellipsoids on the way (each triggers R1) and two beside it, and satisfies the
//! chapter's Assumption 2, which the first test checks numerically.

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::nalgebra::Unit;
use aviary_interfaces::math::{Rot3, Vec3};
use aviary_planning::{Ch4Params, SwitchReason};

use super::ch4_world::{assert_target_reaching, fly, Shape, TangentChoice};

const START: Vec3 = Vec3::new(15.0, 5.0, 7.0);
const GOAL: Vec3 = Vec3::new(-10.0, 35.0, 14.0);

fn rotation(axis: Vec3, degrees: f64) -> Rot3 {
    Rot3::from_axis_angle(&Unit::new_normalize(axis), degrees.to_radians())
}

/// The layout: (centre [m], semi-axes [m], rotation body → world).
fn layout() -> [Ellipsoid; 5] {
    [
        (
            Vec3::new(10.5, 10.5, 8.0),
            Vec3::new(2.3, 1.5, 2.0),
            rotation(Vec3::z(), 30.0),
        ),
        (
            Vec3::new(3.3, 18.7, 9.5),
            Vec3::new(1.8, 2.8, 2.2),
            rotation(Vec3::new(1.0, 0.0, 1.0), 40.0),
        ),
        (
            Vec3::new(-3.8, 27.5, 12.5),
            Vec3::new(2.0, 2.0, 3.0),
            rotation(Vec3::x(), 20.0),
        ),
        (
            Vec3::new(14.0, 27.0, 4.0),
            Vec3::new(3.0, 2.0, 1.5),
            rotation(Vec3::y(), 15.0),
        ),
        (
            Vec3::new(-6.0, 14.0, 16.0),
            Vec3::new(2.5, 1.2, 1.8),
            rotation(Vec3::new(0.0, 1.0, 1.0), 60.0),
        ),
    ]
    .map(|(c, s, r)| Ellipsoid::new(c, s, r).expect("valid ellipsoid"))
}

/// Surface points on a `(θ, φ)` grid of `n × n/2` cells and the largest distance [m]
/// from any surface point to the nearest grid point (the grid's covering radius).
fn surface_samples(e: &Ellipsoid, n: usize) -> (Vec<Vec3>, f64) {
    let (dtheta, dphi) = (
        std::f64::consts::TAU / n as f64,
        std::f64::consts::PI / (n / 2) as f64,
    );
    let mut points = Vec::new();
    for i in 0..n {
        for j in 0..=n / 2 {
            let (theta, phi) = (dtheta * i as f64, dphi * j as f64);
            let q = Vec3::new(theta.cos() * phi.sin(), theta.sin() * phi.sin(), phi.cos());
            points.push(e.to_world(&q.component_mul(&e.semi_axes)));
        }
    }
    // ‖∂x/∂θ‖, ‖∂x/∂φ‖ ≤ the largest semi-axis: every surface point is within half a
    // cell diagonal along the surface, ≤ (dθ + dφ)/2 · max semi-axis, of a grid point.
    (points, 0.5 * (dtheta + dphi) * e.semi_axes.max())
}

#[test]
fn layout_satisfies_assumption_2() {
    // N[C + 2R_min, O_i] ∩ N[C, O_j] = ∅  ⇔  dist(O_i, O_j) > 2C + 2R_min (the
    // neighbourhoods are the sets within C + 2R_min and C of each surface).
    let p = Ch4Params::default();
    let required = 2.0 * p.c + 2.0 * p.min_turn_radius();
    let obstacles = layout();
    for (i, oi) in obstacles.iter().enumerate() {
        let (samples, cover) = surface_samples(oi, 200);
        for (j, oj) in obstacles.iter().enumerate().filter(|(j, _)| *j != i) {
            // signed_distance is 1-Lipschitz: the true surface distance is at least the
            // sampled minimum minus the covering radius.
            let sampled = samples
                .iter()
                .map(|x| oj.signed_distance(x))
                .fold(f64::INFINITY, f64::min);
            let lower_bound = sampled - cover;
            assert!(
                lower_bound > required,
                "O{i}–O{j}: surface distance ≥ {lower_bound:.3} m, need > {required:.3} m"
            );
        }
    }
    // Start and goal outside every C-neighbourhood.
    for (i, o) in obstacles.iter().enumerate() {
        for (point, name) in [(START, "start"), (GOAL, "goal")] {
            assert!(o.signed_distance(&point) > p.c, "{name} within C of O{i}");
        }
    }
}

#[test]
fn optimal_tangents_reach_the_goal_around_three_obstacles() {
    let p = Ch4Params::default();
    let world = layout().map(Shape::Ellipsoid);
    let run = fly(
        &p,
        &world,
        START,
        GOAL - START,
        GOAL,
        TangentChoice::Optimal,
        200.0,
        false,
    );
    let (d_m1, clearance) = assert_target_reaching(&run, &p, GOAL, "five ellipsoids");
    assert!(
        d_m1 > 0.99 && clearance > 0.9,
        "d_m1 {d_m1}, clearance {clearance}"
    );
    // R1 fires once for each of the three obstacles on the way, in order, each manoeuvre
    // ended by R2.
    let maneuvers: Vec<u32> = run.maneuvers().into_iter().map(|(_, id)| id).collect();
    assert_eq!(maneuvers, [0, 1, 2]);
    let reasons: Vec<_> = run
        .samples
        .iter()
        .filter_map(|s| s.out.switch.map(|w| w.reason))
        .collect();
    assert_eq!(
        reasons,
        [SwitchReason::R1ReachedC, SwitchReason::R2HeadingToGoal].repeat(3)
    );
}
