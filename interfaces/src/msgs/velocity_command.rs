//! Velocity input of the single integrator (thesis ch9).

use super::Header;
use crate::zero_copy::*;

crate::message! {
    /// `u` of ṗ = u (eq. `equ:ch9:maxInput`: ‖u‖ ≤ u_max), held until the next one. The
    /// command of `integrator` vehicles: exactly one publisher. Publisher: planning
    /// (or the consensus role, later). Consumers: sim, recorder.
    #[type_name = "aviary::VelocityCommand"]
    pub struct VelocityCommand {
        [""] pub header: Header,
        /// `u`: velocity, world ENU.
        ["m/s"] pub velocity: [f64; 3],
    }
}
crate::impl_stamped!(VelocityCommand);
