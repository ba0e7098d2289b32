//! The integrated state of one quadrotor.

use aviary_interfaces::math::{Quat, Vec3};

use aviary_interfaces::vehicles::QuadrotorParams;

/// Full rigid-body-plus-rotor state of one quadrotor; the dynamics step advances it,
/// nothing else is hidden anywhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadrotorState {
    /// Centre-of-mass position [m], world ENU.
    pub position: Vec3,
    /// Centre-of-mass velocity [m/s], world ENU.
    pub velocity: Vec3,
    /// Attitude, body → world.
    pub attitude: Quat,
    /// Angular velocity ω [rad/s], body frame.
    pub angular_velocity: Vec3,
    /// Actual rotor speeds [rad/s], in the mixer's rotor order.
    pub rotor_speeds: [f64; 4],
}

impl QuadrotorState {
    /// At rest and level at `position` [m], rotors spinning at hover speed, so that the
    /// state is an equilibrium of the dynamics.
    pub fn hover_at(position: Vec3, params: &QuadrotorParams) -> Self {
        Self {
            position,
            velocity: Vec3::zeros(),
            attitude: Quat::identity(),
            angular_velocity: Vec3::zeros(),
            rotor_speeds: [params.hover_rotor_speed(); 4],
        }
    }

    /// True when every component is finite (the step turns no finite state into NaN,
    /// but a caller can feed one in).
    pub fn is_finite(&self) -> bool {
        self.position.iter().all(|v| v.is_finite())
            && self.velocity.iter().all(|v| v.is_finite())
            && self.attitude.coords.iter().all(|v| v.is_finite())
            && self.angular_velocity.iter().all(|v| v.is_finite())
            && self.rotor_speeds.iter().all(|v| v.is_finite())
    }
}
