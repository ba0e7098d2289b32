//! ḋ of an approaching / receding obstacle: sign and magnitude.

use aviary_interfaces::math::Vec3;
use aviary_sensing::{SensingParams, SensingState};

use super::camera::{look, Sphere};

const GOAL: Vec3 = Vec3::new(8.0, 0.0, 1.0);

/// Flies at `speed` along x from `x0` for 1 s at 30 Hz, looking at a sphere at x = 4;
/// `tell_velocity` passes the velocity (restart value) or zero. Returns all ḋ.
fn fly(x0: f64, speed: f64, tell_velocity: bool) -> Vec<f64> {
    let s = Sphere {
        centre: Vec3::new(4.0, 0.2, 1.1),
        radius: 0.5,
    };
    let params = SensingParams::default();
    let mut state = SensingState::default();
    let v = Vec3::x() * speed;
    (0..30)
        .map(|k| {
            let t = f64::from(k) / 30.0;
            let told = if tell_velocity { v } else { Vec3::zeros() };
            let out = look(
                &mut state,
                &params,
                &[&s],
                Vec3::new(x0 + speed * t, 0.0, 1.0),
                told,
                GOAL,
                t,
            );
            assert!(out.obstacle_seen);
            out.d_dot
        })
        .collect()
}

/// ḋ of the analytic sphere along the straight flight at `x`.
fn analytic(x: f64, speed: f64) -> f64 {
    let rel = Vec3::new(x, 0.0, 1.0) - Vec3::new(4.0, 0.2, 1.1);
    speed * rel.x / rel.norm()
}

#[test]
fn approaching_obstacle_gives_negative_rate_of_the_right_magnitude() {
    let rates = fly(0.0, 0.5, true);
    // First sample: the kinematic restart value, already right.
    assert!((rates[0] - analytic(0.0, 0.5)).abs() < 0.01, "{}", rates[0]);
    for (k, r) in rates.iter().enumerate().skip(1) {
        let expected = analytic(0.5 * f64::from(k as u32) / 30.0, 0.5);
        assert!(
            *r < 0.0 && (r - expected).abs() < 0.03,
            "k={k}: {r} vs {expected}"
        );
    }
}

#[test]
fn receding_obstacle_gives_positive_rate() {
    // Flying backwards (camera still facing the sphere).
    let rates = fly(2.0, -0.5, true);
    assert!(rates.iter().all(|r| *r > 0.0));
    assert!(
        (rates[29] - analytic(2.0 - 0.5 * 29.0 / 30.0, -0.5)).abs() < 0.03,
        "{}",
        rates[29]
    );
}

#[test]
fn finite_differences_alone_converge_to_the_rate() {
    // Velocity withheld: the first sample restarts at 0, the differences take over.
    let rates = fly(0.0, 0.5, false);
    assert_eq!(rates[0], 0.0);
    for (k, r) in rates.iter().enumerate().skip(8) {
        let expected = analytic(0.5 * f64::from(k as u32) / 30.0, 0.5);
        assert!((r - expected).abs() < 0.03, "k={k}: {r} vs {expected}");
    }
}
