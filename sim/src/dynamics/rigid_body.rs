//! Quadrotor rigid-body dynamics with first-order rotor lag, integrated by RK4.
//!
//! Thesis eq. (ch5 `quadrotorModel`, same as ch7 `model1`–`model4`):
//!
//! ```text
//! ṗ = v
//! v̇ = −g e₃ + (F/m) R e₃          (F = Σ k_f ωᵢ², the thesis' T = F/m)
//! Ṙ = R ω̂                         (here as q̇ = ½ q ⊗ (0, ω))
//! ω̇ = J⁻¹ (−ω × Jω + τ)
//! ```
//!
//! plus the motors ω̇ᵢ = (ω_cmd,i − ωᵢ)/τ_m, with (F, τ) from [`mixer::wrench`] of the
//! actual rotor speeds. No aerodynamic drag, no ground contact (the world does that).

use aviary_interfaces::math::{e3, nalgebra, Quat, Vec3};

use super::mixer;
use super::rk4::rk4_step;
use super::state::QuadrotorState;
use aviary_interfaces::vehicles::QuadrotorParams;

/// The state packed for the integrator: p (0..3), v (3..6), quaternion coords
/// (x, y, z, w) (6..10), ω (10..13), rotor speeds (13..17).
type Packed = nalgebra::SVector<f64, 17>;

/// Error of [`step`]; the state is left untouched.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StepError {
    /// `dt` is not finite and strictly positive.
    #[error("dynamics time step must be finite and > 0 s, got {dt}")]
    TimeStep {
        /// The rejected step [s].
        dt: f64,
    },
    /// A rotor speed command is NaN or infinite.
    #[error("rotor {index} speed command is not finite: {value}")]
    RotorCommand {
        /// Rotor index in mixer order.
        index: usize,
        /// The rejected command [rad/s].
        value: f64,
    },
}

fn pack(s: &QuadrotorState) -> Packed {
    let q = s.attitude.coords;
    let mut x = Packed::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&s.position);
    x.fixed_rows_mut::<3>(3).copy_from(&s.velocity);
    x.fixed_rows_mut::<4>(6).copy_from(&q);
    x.fixed_rows_mut::<3>(10).copy_from(&s.angular_velocity);
    for (i, w) in s.rotor_speeds.iter().enumerate() {
        x[13 + i] = *w;
    }
    x
}

fn unpack(x: &Packed) -> QuadrotorState {
    let q = nalgebra::Quaternion::from(x.fixed_rows::<4>(6).into_owned());
    QuadrotorState {
        position: x.fixed_rows::<3>(0).into_owned(),
        velocity: x.fixed_rows::<3>(3).into_owned(),
        attitude: Quat::new_normalize(q),
        angular_velocity: x.fixed_rows::<3>(10).into_owned(),
        rotor_speeds: std::array::from_fn(|i| x[13 + i]),
    }
}

/// World-frame acceleration v̇ [m/s²] of thesis eq. (ch5 `quadrotorModel`), from the
/// state's actual rotor speeds. This is what the simulator reports as the vehicle's
/// linear acceleration (an accelerometer measures it plus g e₃, in body axes).
pub fn linear_acceleration(params: &QuadrotorParams, state: &QuadrotorState) -> Vec3 {
    let (thrust, _) = mixer::wrench(params, &state.rotor_speeds);
    state.attitude * (e3() * (thrust / params.mass)) - e3() * params.gravity
}

/// Body-frame angular acceleration ω̇ = J⁻¹(−ω × Jω + τ) [rad/s²] of thesis eq.
/// (ch5 `quadrotorModel`), from the state's actual rotor speeds.
pub fn angular_acceleration(params: &QuadrotorParams, state: &QuadrotorState) -> Vec3 {
    let (_, torque) = mixer::wrench(params, &state.rotor_speeds);
    let w = state.angular_velocity;
    let jw = params.inertia.component_mul(&w);
    (torque - w.cross(&jw)).component_div(&params.inertia)
}

fn derivative(params: &QuadrotorParams, cmd: &[f64; 4], x: &Packed) -> Packed {
    let s = unpack(x);
    let q = nalgebra::Quaternion::from(x.fixed_rows::<4>(6).into_owned());
    let q_dot = q * nalgebra::Quaternion::from_imag(s.angular_velocity) * 0.5;
    let mut dx = Packed::zeros();
    dx.fixed_rows_mut::<3>(0).copy_from(&s.velocity);
    dx.fixed_rows_mut::<3>(3)
        .copy_from(&linear_acceleration(params, &s));
    dx.fixed_rows_mut::<4>(6).copy_from(&q_dot.coords);
    dx.fixed_rows_mut::<3>(10)
        .copy_from(&angular_acceleration(params, &s));
    for i in 0..4 {
        dx[13 + i] = (cmd[i] - s.rotor_speeds[i]) / params.motor_time_constant;
    }
    dx
}

/// Advances `state` by `dt` [s] with rotor speed commands `rotor_cmd` [rad/s] held
/// over the step (clamped to the rotor limits); one RK4 step, the attitude quaternion
/// renormalised afterwards. A `dt` longer than the motor time constant is split into
/// equal RK4 sub-steps no longer than τ_m, so the stiff rotor lag stays stable (RK4
/// diverges beyond dt ≈ 2.8 τ_m). Keeps no state of its own: the same inputs give the
/// same output bit for bit.
pub fn step(
    params: &QuadrotorParams,
    state: &mut QuadrotorState,
    rotor_cmd: &[f64; 4],
    dt: f64,
) -> Result<(), StepError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(StepError::TimeStep { dt });
    }
    if let Some((index, value)) = rotor_cmd
        .iter()
        .copied()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
    {
        return Err(StepError::RotorCommand { index, value });
    }
    let cmd = rotor_cmd.map(|w| w.clamp(params.rotor_speed_min, params.rotor_speed_max));
    let substeps = (dt / params.motor_time_constant).ceil().max(1.0);
    let h = dt / substeps;
    let mut x = pack(state);
    for _ in 0..substeps as usize {
        x = pack(&unpack(&rk4_step(&x, h, |x| derivative(params, &cmd, x))));
    }
    *state = unpack(&x);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_is_an_equilibrium() {
        for p in [
            QuadrotorParams::research_1kg(),
            QuadrotorParams::crazyflie(),
        ] {
            let start = Vec3::new(1.0, -2.0, 3.0);
            let mut s = QuadrotorState::hover_at(start, &p);
            let cmd = s.rotor_speeds;
            for _ in 0..1000 {
                step(&p, &mut s, &cmd, 1e-3).expect("valid step");
            }
            assert!((s.position - start).norm() < 1e-9, "{}", s.position);
            assert!(s.velocity.norm() < 1e-9, "{}", s.velocity);
            assert!(s.attitude.angle() < 1e-12);
            assert!(s.angular_velocity.norm() < 1e-12);
            assert!(linear_acceleration(&p, &s).norm() < 1e-9);
        }
    }

    #[test]
    fn unbalanced_rotors_do_move_it() {
        // Guards the equilibrium test against a step that does nothing.
        let p = QuadrotorParams::research_1kg();
        let mut s = QuadrotorState::hover_at(Vec3::zeros(), &p);
        let h = p.hover_rotor_speed();
        step(&p, &mut s, &[h, 1.05 * h, 1.05 * h, h], 0.1).expect("valid step");
        assert!(s.angular_velocity.x > 0.0);
        let mut s = QuadrotorState::hover_at(Vec3::zeros(), &p);
        for _ in 0..100 {
            step(&p, &mut s, &[0.0; 4], 1e-3).expect("valid step");
        }
        assert!(s.velocity.z < -0.5 && s.rotor_speeds[0] < 0.5 * h, "{s:?}");
        // One long step (8 τ_m) is sub-stepped: stable and close to the fine result.
        let mut long = QuadrotorState::hover_at(Vec3::zeros(), &p);
        step(&p, &mut long, &[0.0; 4], 0.1).expect("valid step");
        assert!(
            (long.velocity - s.velocity).norm() < 2e-2,
            "{long:?} vs {s:?}"
        );
    }

    /// Rotor commands that excite every axis, as a smooth function of time.
    fn excitation(p: &QuadrotorParams, t: f64) -> [f64; 4] {
        let h = p.hover_rotor_speed();
        std::array::from_fn(|i| {
            let phase = i as f64 * 1.3;
            h * (1.0 + 0.08 * (3.0 * t + phase).sin() + 0.03 * (7.0 * t - phase).cos())
        })
    }

    /// Simulates 1 s with commands sampled at the step start (zero-order hold per step,
    /// so the command is part of the discretisation: compare with commands held on a
    /// coarse grid instead, which all step sizes share).
    fn simulate(p: &QuadrotorParams, dt: f64) -> QuadrotorState {
        let hold = 0.05;
        let mut s = QuadrotorState::hover_at(Vec3::zeros(), p);
        s.angular_velocity = Vec3::new(1.0, -0.5, 2.0);
        s.velocity = Vec3::new(0.5, 0.0, 0.2);
        let steps_per_hold = (hold / dt).round() as usize;
        for k in 0..20 {
            let cmd = excitation(p, k as f64 * hold);
            for _ in 0..steps_per_hold {
                step(p, &mut s, &cmd, dt).expect("valid step");
            }
        }
        s
    }

    fn distance(a: &QuadrotorState, b: &QuadrotorState) -> f64 {
        let dq = a.attitude.rotation_to(&b.attitude).angle();
        let dr: f64 = a
            .rotor_speeds
            .iter()
            .zip(&b.rotor_speeds)
            .map(|(x, y)| ((x - y) / 100.0).powi(2))
            .sum();
        ((a.position - b.position).norm_squared()
            + (a.velocity - b.velocity).norm_squared()
            + dq * dq
            + (a.angular_velocity - b.angular_velocity).norm_squared()
            + dr)
            .sqrt()
    }

    #[test]
    fn rk4_global_error_is_fourth_order() {
        let p = QuadrotorParams::research_1kg();
        let reference = simulate(&p, 0.05 / 1024.0);
        // Starts spinning at ‖ω‖ ≈ 2.3 rad/s and keeps spinning: a real rotation test.
        assert!(reference.angular_velocity.norm() > 1.0, "{reference:?}");
        let dts = [0.05 / 16.0, 0.05 / 32.0, 0.05 / 64.0];
        let errors: Vec<f64> = dts
            .iter()
            .map(|dt| distance(&simulate(&p, *dt), &reference))
            .collect();
        for pair in errors.windows(2) {
            let ratio = pair[0] / pair[1];
            assert!((14.0..18.5).contains(&ratio), "errors {errors:?}");
        }
    }

    #[test]
    fn rejects_bad_inputs_and_keeps_state() {
        let p = QuadrotorParams::research_1kg();
        let mut s = QuadrotorState::hover_at(Vec3::zeros(), &p);
        let before = s;
        let cmd = s.rotor_speeds;
        assert_eq!(
            step(&p, &mut s, &cmd, 0.0),
            Err(StepError::TimeStep { dt: 0.0 })
        );
        let bad = [cmd[0], f64::NAN, cmd[2], cmd[3]];
        assert!(matches!(
            step(&p, &mut s, &bad, 1e-3),
            Err(StepError::RotorCommand { index: 1, .. })
        ));
        assert_eq!(s, before);
    }

    // Independent checks of the equations of motion (issue 12, "tests that prove less
    // than they claim"): each against a closed form, not against the integrator.

    #[test]
    fn free_fall_follows_the_closed_form() {
        for p in [
            QuadrotorParams::research_1kg(),
            QuadrotorParams::crazyflie(),
        ] {
            // Rotors held at their lowest speed from the start (no lag transient): a
            // constant vertical acceleration a = 4 k_f ω_min² / m − g.
            let w = p.rotor_speed_min;
            let a = 4.0 * p.k_thrust * w * w / p.mass - p.gravity;
            assert!(
                a < -0.5 * p.gravity,
                "the lowest thrust must not hold it up"
            );
            let z0 = 50.0;
            let mut s = QuadrotorState::hover_at(Vec3::new(0.0, 0.0, z0), &p);
            s.rotor_speeds = [w; 4];
            let (dt, steps) = (1e-3, 2000);
            for _ in 0..steps {
                step(&p, &mut s, &[0.0; 4], dt).expect("valid step");
            }
            let t = dt * steps as f64;
            // z(t) = z0 + a t²/2, v(t) = a t; RK4 is exact on a quadratic.
            assert!(
                (s.position.z - (z0 + 0.5 * a * t * t)).abs() < 1e-9,
                "{s:?}"
            );
            assert!((s.velocity.z - a * t).abs() < 1e-9, "{s:?}");
            assert!(s.position.xy().norm() < 1e-12 && s.attitude.angle() < 1e-12);
        }
    }

    #[test]
    fn a_torque_free_spin_keeps_its_world_angular_momentum_and_energy() {
        let p = QuadrotorParams::research_1kg();
        let mut s = QuadrotorState::hover_at(Vec3::zeros(), &p);
        // Equal rotor speeds: zero torque (the yaw torques of the two spin
        // directions cancel), so only the gyroscopic term −ω × Jω acts.
        let (_, torque) = mixer::wrench(&p, &s.rotor_speeds);
        assert!(torque.norm() < 1e-15, "{torque}");
        s.angular_velocity = Vec3::new(1.0, -0.4, 2.5);
        let momentum =
            |s: &QuadrotorState| s.attitude * p.inertia.component_mul(&s.angular_velocity);
        let energy = |s: &QuadrotorState| {
            0.5 * s
                .angular_velocity
                .dot(&p.inertia.component_mul(&s.angular_velocity))
        };
        let (l0, e0) = (momentum(&s), energy(&s));
        let cmd = s.rotor_speeds;
        let mut turned = 0.0f64;
        for _ in 0..2000 {
            step(&p, &mut s, &cmd, 1e-3).expect("valid step");
            turned = turned.max(s.attitude.angle());
        }
        assert!(turned > 1.0, "it spun ({turned} rad)");
        assert!(
            (momentum(&s) - l0).norm() < 1e-9 * l0.norm(),
            "L {} → {}",
            l0,
            momentum(&s)
        );
        assert!(
            (energy(&s) - e0).abs() < 1e-9 * e0,
            "E {e0} → {}",
            energy(&s)
        );
        // J is not isotropic: ω itself precesses in the body (a real gyroscopic test).
        assert!((s.angular_velocity - Vec3::new(1.0, -0.4, 2.5)).norm() > 1e-3);
    }

    #[test]
    fn hover_thrust_is_the_weight_and_more_thrust_accelerates_by_the_excess() {
        for p in [
            QuadrotorParams::research_1kg(),
            QuadrotorParams::crazyflie(),
        ] {
            let h = p.hover_rotor_speed();
            let (thrust, torque) = mixer::wrench(&p, &[h; 4]);
            assert!(
                (thrust - p.mass * p.gravity).abs() < 1e-12 * thrust,
                "{thrust}"
            );
            assert!(torque.norm() < 1e-12);
            // 10 % more rotor speed: 21 % more thrust, a = 0.21 g upwards, level.
            let mut s = QuadrotorState::hover_at(Vec3::zeros(), &p);
            s.rotor_speeds = [1.1 * h; 4];
            let a = linear_acceleration(&p, &s);
            assert!(
                (a - Vec3::new(0.0, 0.0, 0.21 * p.gravity)).norm() < 1e-12,
                "{a}"
            );
        }
    }
}
