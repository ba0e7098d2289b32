//! The flight controller inside the simulator (the PX4 of the real vehicle): tracks a
//! (collective thrust, attitude, body-rate feed-forward) setpoint with the geometric
//! SO(3) law and turns it into rotor speed commands through the mixer.
//!
//! Thesis ch5 §Control (after eq. `thrustInput`), from Lee, Leok, McClamroch,
//! "Geometric tracking control of a quadrotor UAV on SE(3)", CDC 2010, as used by
//! Mellinger & Kumar, ICRA 2011:
//!
//! ```text
//! e_R = ½ (R_desᵀ R − Rᵀ R_des)^∨
//! e_ω = ω − Rᵀ R_des ω_des
//! τ   = −K_R e_R − K_ω e_ω + ω × Jω
//! ```
//!
//! ω_des is given in the desired body frame and moved into the actual one by Rᵀ R_des
//! (Lee 2010); at R = R_des this is the thesis' e_ω = ω − ω_des.
//! The thesis' τ omits the gyroscopic term ω × Jω; it is added here (Lee 2010) so the
//! closed loop is J ė_ω ≈ −K_R e_R − K_ω e_ω independent of the spin.

use aviary_interfaces::math::{Mat3, Quat, Vec3};

use super::mixer;
use super::state::QuadrotorState;
use aviary_interfaces::vehicles::QuadrotorParams;

/// Setpoint of the attitude controller (what an offboard position controller sends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeSetpoint {
    /// Collective thrust along body z [N].
    pub thrust: f64,
    /// Desired attitude R_des, body → world.
    pub attitude: Quat,
    /// Body-rate feed-forward ω_des [rad/s], desired body frame; zero when not used.
    pub body_rate: Vec3,
}

impl AttitudeSetpoint {
    /// Thrust [N] and attitude, no body-rate feed-forward.
    pub fn new(thrust: f64, attitude: Quat) -> Self {
        Self {
            thrust,
            attitude,
            body_rate: Vec3::zeros(),
        }
    }

    /// The same setpoint with body-rate feed-forward ω_des [rad/s], desired body frame.
    pub fn with_body_rate(self, body_rate: Vec3) -> Self {
        Self { body_rate, ..self }
    }
}

/// Diagonal gains of the geometric attitude law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeGains {
    /// K_R, per body axis [N m/rad].
    pub k_r: Vec3,
    /// K_ω, per body axis [N m s/rad].
    pub k_omega: Vec3,
}

impl AttitudeGains {
    /// Gains that make each small-angle axis J θ̈ = −K_R θ − K_ω θ̇ a second-order
    /// system with natural frequency `omega_n` [rad/s] (roll, pitch, yaw) and damping
    /// ratio `zeta`: K_R = J ω_n², K_ω = 2 ζ ω_n J.
    pub fn from_bandwidth(params: &QuadrotorParams, omega_n: Vec3, zeta: f64) -> Self {
        let j = params.inertia;
        Self {
            k_r: j.component_mul(&omega_n.component_mul(&omega_n)),
            k_omega: j.component_mul(&omega_n) * (2.0 * zeta),
        }
    }

    /// Gains for [`QuadrotorParams::research_1kg`]: ω_n = 20 rad/s roll/pitch (well
    /// below the 80 rad/s motor pole 1/τ_m), 8 rad/s yaw (yaw authority is ~10× smaller:
    /// k_torque/k_thrust = 0.016 m vs a 0.15 m lever), ζ = 0.9:
    /// K_R = (4.0, 4.0, 1.28) N m/rad, K_ω = (0.36, 0.36, 0.288) N m s/rad.
    pub fn research_1kg() -> Self {
        Self::from_bandwidth(
            &QuadrotorParams::research_1kg(),
            Vec3::new(20.0, 20.0, 8.0),
            0.9,
        )
    }

    /// Gains for [`QuadrotorParams::crazyflie`]: the same ω_n = (20, 20, 8) rad/s and
    /// ζ = 0.9, scaled by its inertia: K_R ≈ (6.63e-3, 6.66e-3, 1.87e-3) N m/rad,
    /// K_ω ≈ (5.97e-4, 6.00e-4, 4.21e-4) N m s/rad.
    pub fn crazyflie() -> Self {
        Self::from_bandwidth(
            &QuadrotorParams::crazyflie(),
            Vec3::new(20.0, 20.0, 8.0),
            0.9,
        )
    }
}

/// vee map of a skew-symmetric matrix: (ŵ)^∨ = w.
fn vee(m: &Mat3) -> Vec3 {
    Vec3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)])
}

/// Attitude error e_R = ½ (R_desᵀ R − Rᵀ R_des)^∨ (thesis ch5 §Control), body frame;
/// equals sin(θ) n for a rotation error of angle θ about body axis n.
pub fn attitude_error(attitude: &Quat, desired: &Quat) -> Vec3 {
    let r = attitude.to_rotation_matrix().into_inner();
    let r_des = desired.to_rotation_matrix().into_inner();
    vee(&(r_des.transpose() * r - r.transpose() * r_des)) * 0.5
}

/// The geometric attitude controller; holds only its gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeController {
    /// Law gains.
    pub gains: AttitudeGains,
}

impl AttitudeController {
    /// A controller with `gains`.
    pub fn new(gains: AttitudeGains) -> Self {
        Self { gains }
    }

    /// Body torque τ [N m] of the geometric law for `state` and `setpoint`.
    pub fn torque(
        &self,
        params: &QuadrotorParams,
        state: &QuadrotorState,
        setpoint: &AttitudeSetpoint,
    ) -> Vec3 {
        let e_r = attitude_error(&state.attitude, &setpoint.attitude);
        let w = state.angular_velocity;
        let transport = state.attitude.inverse() * setpoint.attitude;
        let e_w = w - transport * setpoint.body_rate;
        let gyro = w.cross(&params.inertia.component_mul(&w));
        -self.gains.k_r.component_mul(&e_r) - self.gains.k_omega.component_mul(&e_w) + gyro
    }

    /// Rotor speed commands [rad/s] realising the setpoint's thrust and the law's
    /// torque ([`mixer::allocate`], which clamps to the rotor limits).
    pub fn rotor_commands(
        &self,
        params: &QuadrotorParams,
        state: &QuadrotorState,
        setpoint: &AttitudeSetpoint,
    ) -> [f64; 4] {
        let torque = self.torque(params, state, setpoint);
        mixer::allocate(params, setpoint.thrust, &torque)
    }
}

#[cfg(test)]
mod tests {
    use super::super::rigid_body::step;
    use super::*;

    #[test]
    fn attitude_error_matches_sine_of_angle() {
        let axis = Vec3::new(1.0, 2.0, -0.5).normalize();
        let theta = 0.7;
        let desired = Quat::from_euler_angles(0.1, -0.2, 1.0);
        let attitude = desired * Quat::from_scaled_axis(axis * theta);
        let e = attitude_error(&attitude, &desired);
        assert!((e - axis * theta.sin()).norm() < 1e-12, "{e}");
    }

    /// Flies `setpoint` from a state 30° off it; returns the error angle [rad] over time
    /// sampled at 1 kHz, with the controller and the dynamics both at 1 kHz.
    fn fly(params: &QuadrotorParams, gains: AttitudeGains, axis: Vec3) -> Vec<f64> {
        let ctrl = AttitudeController::new(gains);
        let desired = Quat::from_euler_angles(0.05, 0.0, 0.3);
        let mut s = QuadrotorState::hover_at(Vec3::zeros(), params);
        s.attitude = desired * Quat::from_scaled_axis(axis.normalize() * 30f64.to_radians());
        let sp = AttitudeSetpoint::new(params.mass * params.gravity, desired);
        let mut errors = Vec::new();
        for _ in 0..3000 {
            let cmd = ctrl.rotor_commands(params, &s, &sp);
            step(params, &mut s, &cmd, 1e-3).expect("valid step");
            errors.push(s.attitude.angle_to(&desired));
        }
        errors
    }

    fn check_converges(errors: &[f64]) {
        let one_deg = 1f64.to_radians();
        // Below 1° by 1 s, and stays there to 3 s.
        let late = errors[1000..].iter().cloned().fold(0.0, f64::max);
        assert!(
            late < one_deg,
            "max error after 1 s: {}°",
            late.to_degrees()
        );
        let end = errors[errors.len() - 1];
        assert!(end < 0.01 * one_deg, "final error {}°", end.to_degrees());
        // It starts at 30°: the test would fail if nothing happened.
        assert!(errors[0] > 29f64.to_radians());
    }

    #[test]
    fn tilt_error_of_30_degrees_recovers_research_1kg() {
        let p = QuadrotorParams::research_1kg();
        for axis in [Vec3::x(), Vec3::y(), Vec3::new(1.0, -1.0, 0.0)] {
            check_converges(&fly(&p, AttitudeGains::research_1kg(), axis));
        }
    }

    #[test]
    fn mixed_error_with_yaw_recovers_research_1kg() {
        let p = QuadrotorParams::research_1kg();
        for axis in [Vec3::z(), Vec3::new(1.0, 1.0, 1.0)] {
            check_converges(&fly(&p, AttitudeGains::research_1kg(), axis));
        }
    }

    #[test]
    fn error_of_30_degrees_recovers_crazyflie() {
        let p = QuadrotorParams::crazyflie();
        for axis in [Vec3::x(), Vec3::new(1.0, 1.0, 1.0)] {
            check_converges(&fly(&p, AttitudeGains::crazyflie(), axis));
        }
    }

    #[test]
    fn body_rate_feed_forward_is_tracked() {
        // Setpoint rotating about body z at 1 rad/s with matching feed-forward: the
        // error stays small once converged.
        let p = QuadrotorParams::research_1kg();
        let ctrl = AttitudeController::new(AttitudeGains::research_1kg());
        let mut s = QuadrotorState::hover_at(Vec3::zeros(), &p);
        let rate = Vec3::new(0.0, 0.0, 1.0);
        let mut worst: f64 = 0.0;
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            let desired = Quat::from_scaled_axis(rate * t);
            let sp = AttitudeSetpoint::new(p.mass * p.gravity, desired).with_body_rate(rate);
            let cmd = ctrl.rotor_commands(&p, &s, &sp);
            step(&p, &mut s, &cmd, 1e-3).expect("valid step");
            if k > 1500 {
                let now = Quat::from_scaled_axis(rate * (t + 1e-3));
                worst = worst.max(s.attitude.angle_to(&now));
            }
        }
        assert!(worst < 0.2f64.to_radians(), "{}°", worst.to_degrees());
    }
}
