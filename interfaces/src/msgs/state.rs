//! Vehicle ground-truth state.

use super::Header;
use crate::math::{Quat, Vec3};
use crate::zero_copy::*;

/// `State::status` bit: the vehicle touches an obstacle now.
pub const STATUS_COLLIDING: u32 = 1;
/// `State::status` bit: the vehicle has reached its goal (within the goal tolerance).
pub const STATUS_GOAL_REACHED: u32 = 2;

crate::message! {
    /// Ground-truth vehicle state from the simulator (stands in for the state estimate).
    /// Publisher: sim. Consumers: sensing, planning, control, recorder, tools.
    #[type_name = "aviary::State"]
    pub struct State {
        [""] pub header: Header,
        /// Position of the centre of mass, world ENU.
        ["m"] pub position: [f64; 3],
        /// Velocity, world ENU.
        ["m/s"] pub velocity: [f64; 3],
        /// Linear acceleration, world ENU.
        ["m/s^2"] pub acceleration: [f64; 3],
        /// Attitude quaternion body → world, (w, x, y, z).
        [""] pub attitude: [f64; 4],
        /// Angular velocity, body frame.
        ["rad/s"] pub angular_velocity: [f64; 3],
        /// Rotor speeds (X layout: front-right, rear-left, front-left, rear-right).
        ["rad/s"] pub rotor_speeds: [f64; 4],
        /// Distance from the centre of mass to the nearest obstacle surface (+inf: none).
        ["m"] pub clearance: f64,
        /// Status bits: `STATUS_COLLIDING`, `STATUS_GOAL_REACHED`.
        [""] pub status: u32,
        [""] pub pad: u32,
    }
}
crate::impl_stamped!(State);

impl State {
    pub fn position(&self) -> Vec3 {
        Vec3::from(self.position)
    }
    pub fn velocity(&self) -> Vec3 {
        Vec3::from(self.velocity)
    }
    pub fn attitude(&self) -> Quat {
        let [w, x, y, z] = self.attitude;
        Quat::from_quaternion(nalgebra::Quaternion::new(w, x, y, z))
    }
}

/// Quaternion → `[w, x, y, z]`.
pub fn quat_to_array(q: &Quat) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}
