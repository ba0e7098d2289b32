//! X-configuration mixer: rotor speeds ↔ (collective thrust, body torque).
//!
//! Rotor layout, seen from above (body x forward, y left), numbered counter-clockwise
//! from front-right; spin directions alternate around the ring:
//!
//! ```text
//!        x
//!    1 ↻   0 ↺        0: front-right (−45°),  counter-clockwise
//!  y ←  ╳             1: front-left  (+45°),  clockwise
//!    2 ↺   3 ↻        2: rear-left   (+135°), counter-clockwise
//!                     3: rear-right  (−135°), clockwise
//! ```
//!
//! Rotor i at angle θᵢ gives thrust fᵢ = k_f ωᵢ² along body z, the roll/pitch torque
//! l (sin θᵢ, −cos θᵢ) fᵢ, and a drag reaction −sᵢ k_m ωᵢ² about body z (sᵢ = +1 for a
//! counter-clockwise rotor: the body is pushed the other way).

use aviary_interfaces::math::Vec3;

use aviary_interfaces::vehicles::QuadrotorParams;

/// Spin of each rotor about body +z: +1 counter-clockwise, −1 clockwise (seen from above).
pub const ROTOR_SPIN: [f64; 4] = [1.0, -1.0, 1.0, -1.0];

/// Sign of each rotor's body-y coordinate (left = +1), the roll lever.
const ROLL_SIGN: [f64; 4] = [-1.0, 1.0, 1.0, -1.0];
/// Sign of minus each rotor's body-x coordinate (rear = +1), the pitch lever.
const PITCH_SIGN: [f64; 4] = [-1.0, -1.0, 1.0, 1.0];

/// Rotor thrusts fᵢ [N] for the body wrench, no limits: the exact inverse of the
/// linear map thrust/torque = M f (M's rows are orthogonal, so M⁻¹ = Mᵀ/4 after scaling).
fn rotor_forces(params: &QuadrotorParams, thrust: f64, torque: &Vec3) -> [f64; 4] {
    let lever = params.arm_length * std::f64::consts::FRAC_1_SQRT_2;
    let kappa = params.k_torque / params.k_thrust;
    let (tx, ty, tz) = (torque.x / lever, torque.y / lever, -torque.z / kappa);
    std::array::from_fn(|i| {
        0.25 * (thrust + ROLL_SIGN[i] * tx + PITCH_SIGN[i] * ty + ROTOR_SPIN[i] * tz)
    })
}

/// Largest α in [0, 1] with `base + α·delta` inside [lo, hi] for every rotor
/// (`base` is assumed inside).
fn feasible_scale(base: &[f64; 4], delta: &[f64; 4], lo: f64, hi: f64) -> f64 {
    let mut alpha: f64 = 1.0;
    for (b, d) in base.iter().zip(delta) {
        if *d > 0.0 && b + d > hi {
            alpha = alpha.min(((hi - b) / d).max(0.0));
        } else if *d < 0.0 && b + d < lo {
            alpha = alpha.min(((lo - b) / d).max(0.0));
        }
    }
    alpha
}

/// Rotor speeds [rad/s] that produce collective `thrust` [N] along body z and body
/// `torque` [N m], clamped to the rotor limits.
///
/// When the wrench is not reachable the priorities are: collective thrust (clamped to
/// what four rotors can give), then roll/pitch torque (scaled down, direction kept),
/// then yaw torque (scaled down). Inside the limits, [`wrench`] inverts it exactly.
pub fn allocate(params: &QuadrotorParams, thrust: f64, torque: &Vec3) -> [f64; 4] {
    let lo = params.k_thrust * params.rotor_speed_min.powi(2);
    let hi = params.k_thrust * params.rotor_speed_max.powi(2);
    let thrust = if thrust.is_finite() {
        thrust.clamp(4.0 * lo, 4.0 * hi)
    } else {
        4.0 * lo
    };
    let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
    let torque = Vec3::new(finite(torque.x), finite(torque.y), finite(torque.z));

    let base = rotor_forces(params, thrust, &Vec3::zeros());
    let roll_pitch = rotor_forces(params, 0.0, &Vec3::new(torque.x, torque.y, 0.0));
    let alpha = feasible_scale(&base, &roll_pitch, lo, hi);
    let with_rp: [f64; 4] = std::array::from_fn(|i| base[i] + alpha * roll_pitch[i]);
    let yaw = rotor_forces(params, 0.0, &Vec3::new(0.0, 0.0, torque.z));
    let beta = feasible_scale(&with_rp, &yaw, lo, hi);

    std::array::from_fn(|i| {
        let f = (with_rp[i] + beta * yaw[i]).clamp(lo, hi);
        (f / params.k_thrust)
            .sqrt()
            .clamp(params.rotor_speed_min, params.rotor_speed_max)
    })
}

/// Collective thrust [N] along body z and body torque [N m] produced by `rotor_speeds`
/// [rad/s] (the forward map of [`allocate`]; speeds are used as given, no clamping).
pub fn wrench(params: &QuadrotorParams, rotor_speeds: &[f64; 4]) -> (f64, Vec3) {
    let lever = params.arm_length * std::f64::consts::FRAC_1_SQRT_2;
    let mut thrust = 0.0;
    let mut torque = Vec3::zeros();
    for (i, w) in rotor_speeds.iter().enumerate() {
        let w2 = w * w;
        let f = params.k_thrust * w2;
        thrust += f;
        torque.x += lever * ROLL_SIGN[i] * f;
        torque.y += lever * PITCH_SIGN[i] * f;
        torque.z -= ROTOR_SPIN[i] * params.k_torque * w2;
    }
    (thrust, torque)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn round_trip_inside_limits() {
        for p in [
            QuadrotorParams::research_1kg(),
            QuadrotorParams::crazyflie(),
        ] {
            let weight = p.mass * p.gravity;
            // Torques a fraction of what the hover margin allows.
            let lever = p.arm_length * std::f64::consts::FRAC_1_SQRT_2;
            // The Crazyflie hovers at 75 % of its top rotor thrust: keep well inside.
            let t_rp = 0.1 * weight * lever;
            let t_y = 0.1 * weight * p.k_torque / p.k_thrust;
            let cases = [
                (weight, Vec3::zeros()),
                (weight, Vec3::new(t_rp, 0.0, 0.0)),
                (weight, Vec3::new(0.0, -t_rp, 0.0)),
                (weight, Vec3::new(0.0, 0.0, t_y)),
                (
                    1.05 * weight,
                    Vec3::new(-0.5 * t_rp, 0.7 * t_rp, -0.4 * t_y),
                ),
            ];
            for (thrust, torque) in cases {
                let speeds = allocate(&p, thrust, &torque);
                // The case must really be inside the limits, or the test means nothing.
                let inside = |w: &f64| *w > p.rotor_speed_min && *w < p.rotor_speed_max;
                assert!(speeds.iter().all(inside), "{speeds:?}");
                let (t, tau) = wrench(&p, &speeds);
                assert!(close(t, thrust, 1e-9 * weight), "{t} vs {thrust}");
                let scale = t_rp.max(t_y);
                assert!((tau - torque).norm() <= 1e-9 * scale, "{tau} vs {torque}");
            }
        }
    }

    #[test]
    fn torque_signs_follow_right_hand_rule() {
        let p = QuadrotorParams::research_1kg();
        let h = p.hover_rotor_speed();
        // Left rotors (1, 2) faster: positive roll (left side up).
        let (_, tau) = wrench(&p, &[h, 1.1 * h, 1.1 * h, h]);
        assert!(tau.x > 0.0 && close(tau.y, 0.0, 1e-12));
        // Rear rotors (2, 3) faster: positive pitch (nose down).
        let (_, tau) = wrench(&p, &[h, h, 1.1 * h, 1.1 * h]);
        assert!(tau.y > 0.0 && close(tau.x, 0.0, 1e-12));
        // Clockwise rotors (1, 3) faster: the body is pushed counter-clockwise.
        let (_, tau) = wrench(&p, &[h, 1.1 * h, h, 1.1 * h]);
        assert!(tau.z > 0.0);
    }

    #[test]
    fn saturation_keeps_thrust_and_limits() {
        let p = QuadrotorParams::research_1kg();
        let weight = p.mass * p.gravity;
        let huge = Vec3::new(50.0, -30.0, 10.0);
        let speeds = allocate(&p, weight, &huge);
        for w in speeds {
            assert!((p.rotor_speed_min..=p.rotor_speed_max).contains(&w));
        }
        let (t, tau) = wrench(&p, &speeds);
        assert!(close(t, weight, 1e-9));
        // Roll/pitch direction kept.
        let dir = tau.xy().normalize();
        let want = huge.xy().normalize();
        assert!((dir - want).norm() < 1e-9, "{dir} vs {want}");
        // Non-finite input gives finite, in-range output.
        let speeds = allocate(&p, f64::NAN, &Vec3::new(f64::INFINITY, 0.0, 0.0));
        assert!(speeds.iter().all(|w| w.is_finite()));
    }
}
