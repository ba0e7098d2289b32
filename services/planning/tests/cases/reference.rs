//! Reference-model integration: unit heading, exact turns, and v_r, a_r against finite
//! differences of p_r.

use aviary_interfaces::math::Vec3;
use aviary_planning::{Ch5Params, Mode, ReferenceModel, ReferenceState};

use super::rng::Rng;
use super::sphere::{simulate, thesis_sphere};

const MODEL: ReferenceModel = ReferenceModel { c_v: 4.0, mu: 5.0 };

#[test]
fn heading_stays_unit_over_a_million_random_turns() {
    let mut rng = Rng::new(3);
    let mut s = ReferenceState {
        position: Vec3::zeros(),
        heading: Vec3::x(),
        speed: 0.5,
    };
    for _ in 0..1_000_000 {
        let omega = rng.vec(5.0);
        let omega = omega - s.heading * s.heading.dot(&omega);
        s = s.advance(&MODEL, 0.5, &omega, 0.01);
    }
    assert!(
        (s.heading.norm() - 1.0).abs() < 1e-14,
        "‖s_r‖ − 1 = {}",
        s.heading.norm() - 1.0
    );
}

#[test]
fn constant_turn_rate_is_integrated_exactly() {
    // Ω = ω (e₃ × s_r): a level turn at ω = 2 rad/s, V = V₀ = 0.5 m/s, radius V/ω.
    let (omega, v, dt) = (2.0, 0.5, 0.01);
    let mut s = ReferenceState {
        position: Vec3::zeros(),
        heading: Vec3::x(),
        speed: v,
    };
    let steps = 1000;
    for _ in 0..steps {
        let rate = Vec3::z().cross(&s.heading) * omega;
        s = s.advance(&MODEL, v, &rate, dt);
    }
    let t = dt * f64::from(steps);
    let angle = s.heading.y.atan2(s.heading.x);
    let expected = (omega * t + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
        - std::f64::consts::PI;
    assert!(
        (angle - expected).abs() < 1e-10,
        "heading angle {angle} vs {expected}"
    );
    // Position on the circle of radius V/ω centred at (0, V/ω).
    let r = v / omega;
    let on_circle = (s.position - Vec3::new(0.0, r, 0.0)).norm();
    assert!((on_circle - r).abs() < 1e-9, "radius {on_circle} vs {r}");
}

#[test]
fn v_r_and_a_r_match_finite_differences_of_p_r() {
    // Closed loop through acceleration, the avoidance manoeuvre and both switches.
    let dt = 1e-3;
    let run = simulate(
        &Ch5Params::default(),
        &thesis_sphere(),
        Vec3::new(0.0, 2.0, -1.0).normalize(),
        1,
        dt,
        16.0,
    );
    assert!(run
        .outputs
        .iter()
        .any(|o| o.mode == Mode::ObstacleAvoidance));
    let (mut worst_v, mut worst_a) = (0.0f64, 0.0f64);
    for w in run.outputs.windows(3) {
        let (a, b, c) = (&w[0], &w[1], &w[2]);
        // v_r(t_k) ≈ central difference of p_r.
        let v_fd = (c.position - a.position) / (2.0 * dt);
        worst_v = worst_v.max((v_fd - b.velocity).norm());
        // a_r(t_k) ≈ 2 (p_{k+1} − p_k − v_k dt)/dt² over the step where Ω_k is applied.
        let a_fd = (c.position - b.position - b.velocity * dt) * (2.0 / (dt * dt));
        worst_a = worst_a.max((a_fd - b.acceleration).norm());
    }
    assert!(worst_v < 2e-3, "v_r vs finite difference: {worst_v}");
    assert!(worst_a < 0.05, "a_r vs finite difference: {worst_a}");
    let peak_a = run
        .outputs
        .iter()
        .map(|o| o.acceleration.norm())
        .fold(0.0, f64::max);
    assert!(peak_a > 1.0, "the run exercises a_r: peak {peak_a}");
}
