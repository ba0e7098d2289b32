//! One agent's radio beacon: the element of the `swarm/beacon` slice.

use crate::math::Vec3;
use crate::zero_copy::*;

/// `Beacon::flags` bit: the agent has reached its goal region.
pub const BEACON_AT_GOAL: u32 = 1;
/// `Beacon::flags` bit: the agent senses an obstacle within its critical range.
pub const BEACON_NEAR_OBSTACLE: u32 = 2;

crate::message! {
    /// What agent `vehicle` broadcasts about itself each consensus step; the only
    /// way another agent learns of it (through the radio model: range `r_c`, loss,
    /// delay). Element of `swarm/beacon` (publisher: consensus; consumers: consensus,
    /// recorder, tools).
    #[type_name = "aviary::Beacon"]
    pub struct Beacon {
        /// Position `q_i`, world ENU.
        ["m"] pub position: [f64; 3],
        /// Velocity `v_i r_i`, world ENU.
        ["m/s"] pub velocity: [f64; 3],
        /// Orientation `r_i(Θ_i)`, unit, world ENU.
        [""] pub heading: [f64; 3],
        [""] pub vehicle: u32,
        /// `BEACON_AT_GOAL`, `BEACON_NEAR_OBSTACLE`.
        [""] pub flags: u32,
    }
}

impl Beacon {
    pub fn position(&self) -> Vec3 {
        Vec3::from(self.position)
    }
    pub fn velocity(&self) -> Vec3 {
        Vec3::from(self.velocity)
    }
}
