//! Trajectory reference for the tracking controller.

use super::Header;
use crate::zero_copy::*;

/// `TrajectoryReference::mode`: M1, pure pursuit.
pub const MODE_PURE_PURSUIT: u32 = 1;
/// `TrajectoryReference::mode`: M2, obstacle avoidance.
pub const MODE_OBSTACLE_AVOIDANCE: u32 = 2;

crate::message! {
    /// Reference p_r, v_r, a_r and yaw ψ_r (thesis ch5). Publisher: planning.
    /// Consumers: control, recorder.
    #[type_name = "aviary::TrajectoryReference"]
    pub struct TrajectoryReference {
        [""] pub header: Header,
        /// p_r, world ENU.
        ["m"] pub position: [f64; 3],
        /// v_r, world ENU.
        ["m/s"] pub velocity: [f64; 3],
        /// a_r, world ENU.
        ["m/s^2"] pub acceleration: [f64; 3],
        /// ψ_r.
        ["rad"] pub yaw: f64,
        /// ψ̇_r.
        ["rad/s"] pub yaw_rate: f64,
        /// Navigation mode (`MODE_PURE_PURSUIT`, `MODE_OBSTACLE_AVOIDANCE`).
        [""] pub mode: u32,
        [""] pub pad: u32,
    }
}
crate::impl_stamped!(TrajectoryReference);
