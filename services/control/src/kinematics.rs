//! The controller's inputs: the vehicle's measured kinematics and the reference.

use aviary_interfaces::math::{Quat, Vec3};

/// Measured state of the vehicle the tracking law needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleKinematics {
    /// Position p [m], world ENU.
    pub position: Vec3,
    /// Velocity v [m/s], world ENU.
    pub velocity: Vec3,
    /// Attitude R, body → world (only R e₃ is used, for the thrust projection).
    pub attitude: Quat,
}

/// One sample of the flat-output reference (x_r, y_r, z_r, ψ_r) and its derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferencePoint {
    /// Reference position p_r (thesis c_r) [m], world ENU.
    pub position: Vec3,
    /// Reference velocity v_r = ṗ_r [m/s], world ENU.
    pub velocity: Vec3,
    /// Reference acceleration a_r = p̈_r [m/s²], world ENU (feed-forward).
    pub acceleration: Vec3,
    /// Reference yaw ψ_r [rad], about world z from world x.
    pub yaw: f64,
}

impl ReferencePoint {
    /// Hold still at `position` [m] facing `yaw` [rad].
    pub fn hover(position: Vec3, yaw: f64) -> Self {
        Self {
            position,
            velocity: Vec3::zeros(),
            acceleration: Vec3::zeros(),
            yaw,
        }
    }
}
