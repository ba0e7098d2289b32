//! One agent's state: the element of the `swarm/state` slice.

use crate::math::{Quat, Vec3};
use crate::zero_copy::*;

/// `AgentState::proximity_distance` when no obstacle is within the proximity range.
pub const NO_PROXIMITY: f64 = f64::INFINITY;

crate::message! {
    /// Ground truth of one agent from the simulator, as its own onboard estimate (the
    /// agent's own navigation data; what it learns of others comes only as beacons).
    /// Element of `swarm/state` (publisher: sim; consumers: consensus, recorder,
    /// tools).
    ///
    /// `speed`, `angles` and `angle_rates` are the generalised coordinates of the
    /// second-order nonholonomic model (thesis eq. `equ:ch8:model`): `v`,
    /// `Θ = [θ, ψ]` (flight-path and heading angles; `θ ≡ 0` in the planar `m = 2`
    /// variant) and `Ω = Θ̇`, unwrapped as integrated. Other models fill them from
    /// their kinematics (`v = ‖ṗ‖`, angles of the body x axis, rates 0).
    #[type_name = "aviary::AgentState"]
    pub struct AgentState {
        /// Position, world ENU.
        ["m"] pub position: [f64; 3],
        /// Velocity, world ENU.
        ["m/s"] pub velocity: [f64; 3],
        /// Attitude quaternion body → world, (w, x, y, z); body x along `r(Θ)`.
        [""] pub attitude: [f64; 4],
        /// Signed speed `v` along `r(Θ)`.
        ["m/s"] pub speed: f64,
        /// `Θ = [θ, ψ]`.
        ["rad"] pub angles: [f64; 2],
        /// `Ω = [Ω_θ, Ω_ψ] = Θ̇`.
        ["rad/s"] pub angle_rates: [f64; 2],
        /// Distance from the centre to the nearest obstacle surface (+inf: none).
        ["m"] pub clearance: f64,
        /// The agent's proximity sensor: the closest obstacle point `q*` within its
        /// range, world ENU (zeros when none).
        ["m"] pub proximity_point: [f64; 3],
        /// `‖q − q*‖`, or `NO_PROXIMITY` (+inf) when no obstacle is within range.
        ["m"] pub proximity_distance: f64,
        /// Vehicle index (= the part's `first` + the element's index).
        [""] pub vehicle: u32,
        /// `STATUS_COLLIDING`, `STATUS_GOAL_REACHED` (as in `State::status`).
        [""] pub status: u32,
    }
}

impl AgentState {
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
