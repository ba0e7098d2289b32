//! Steering input of the 3D nonholonomic kinematic vehicle (thesis ch4).

use super::Header;
use crate::zero_copy::*;

crate::message! {
    /// `(V, u)` of eq. `equ:ch4:model3D` (ṡ = V a, ȧ = u), held until the next one. The
    /// command of `nonholonomic3d` vehicles: exactly one publisher. Publisher: planning
    /// (kinematic strategies command the vehicle directly, without a controller).
    /// Consumers: sim, recorder. The sim refuses `V ∉ [0, V_max]`, `‖u‖ > ū` and
    /// `|a·u| > 1e-9` (the previous input stays).
    #[type_name = "aviary::SteeringCommand"]
    pub struct SteeringCommand {
        [""] pub header: Header,
        /// `V`: linear speed along the heading.
        ["m/s"] pub speed: f64,
        /// `u`: rate of change of the unit heading, world ENU, perpendicular to it.
        ["1/s"] pub turn_rate: [f64; 3],
    }
}
crate::impl_stamped!(SteeringCommand);
