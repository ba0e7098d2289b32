//! Steering input of the planar unicycle (thesis ch3).

use super::Header;
use crate::zero_copy::*;

crate::message! {
    /// `(V, u)` of the unicycle (ẋ = V cos θ, ẏ = V sin θ, θ̇ = u, eq.
    /// `equ:ch3:constraints`), held until the next one. The command of `unicycle`
    /// vehicles: exactly one publisher. Publisher: planning. Consumers: sim, recorder.
    /// The sim refuses `V ∉ [0, V_max]` and `|u| > u_max`.
    #[type_name = "aviary::PlanarSteering"]
    pub struct PlanarSteering {
        [""] pub header: Header,
        /// `V`: linear speed along the heading.
        ["m/s"] pub speed: f64,
        /// `u`: turn rate, positive counter-clockwise seen from above.
        ["rad/s"] pub turn_rate: f64,
    }
}
crate::impl_stamped!(PlanarSteering);
