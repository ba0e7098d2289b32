//! Acceleration input of the second-order nonholonomic model (thesis ch8).

use crate::zero_copy::*;

crate::message! {
    /// `τ_i = [a_i, α_i]` of eq. `equ:ch8:model` (`v̇ = a`, `Ω̇ = α`), held until the
    /// next one. Element of `swarm/acceleration` (publisher: consensus; consumers:
    /// sim, recorder). In the planar (`m = 2`) variant `alpha[0]` (the flight-path
    /// channel) must be 0.
    #[type_name = "aviary::AccelerationCommand"]
    pub struct AccelerationCommand {
        /// `a`: linear acceleration along `r(Θ)`.
        ["m/s^2"] pub acceleration: f64,
        /// `α = [α_θ, α_ψ]`: angular accelerations of `Θ = [θ, ψ]`.
        ["rad/s^2"] pub angular_acceleration: [f64; 2],
        [""] pub vehicle: u32,
        [""] pub pad: u32,
    }
}
