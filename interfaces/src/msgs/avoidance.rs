//! What the ch4 reactive law did at one step (for recordings and figures).

use super::Header;
use crate::zero_copy::*;

crate::message! {
    /// The chapter-4 law's state at one planning step: mode, the plane of avoidance
    /// `n_Pav = T_i × a(τ)` with `i_n` and `Γ` (eq. `equ:ch4:navigationLaw3D`), the
    /// sliding variable and the `(V, u)` it sent. Publisher: planning (`reactive_ch4`).
    /// Consumers: recorder, tools.
    #[type_name = "aviary::AvoidanceState"]
    pub struct AvoidanceState {
        [""] pub header: Header,
        /// `n_Pav` (unit), world ENU, in M1; zero in M2.
        [""] pub plane_normal: [f64; 3],
        /// `i_n(t)` (unit), world ENU, in M1; zero in M2.
        [""] pub turn_direction: [f64; 3],
        /// `T_i` at the switch τ (unit), world ENU, in M1; zero in M2.
        [""] pub tangent: [f64; 3],
        /// `Γ` ∈ {−1, +1} in M1; 0 in M2.
        [""] pub avoidance_sign: f64,
        /// `σ_d = ḋ + χ(d − d₀)` of the observed obstacle; 0 without one.
        ["m/s"] pub sliding_variable: f64,
        /// `d` used (+inf: no obstacle).
        ["m"] pub distance: f64,
        /// `V` sent.
        ["m/s"] pub speed: f64,
        /// `u` sent, world ENU.
        ["1/s"] pub turn_rate: [f64; 3],
        /// `a·u` of the sent input at the vehicle's heading (the constraint, ≈ 0).
        ["1/s"] pub constraint: f64,
        /// `MODE_PURE_PURSUIT` (M2) or `MODE_OBSTACLE_AVOIDANCE` (M1).
        [""] pub mode: u32,
        /// The avoided (M1) or observed obstacle's id; `u32::MAX`: none.
        [""] pub obstacle_id: u32,
    }
}
crate::impl_stamped!(AvoidanceState);
