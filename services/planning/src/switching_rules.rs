//! Mode-switching rules R1 and R2 of the chapter-5 strategy (thesis §5.4, after
//! Matveev et al. 2011), as pure predicates; the state that makes them events lives in
//! `reactive_ch5`.
//!
//! * **R1** (M1 → M2): `d(t_s1) = C` and `ḋ(t_s1) < 0`, checked with a tolerance
//!   (ch. 5 remark): `d ≤ C + tol` and `ḋ < 0`.
//! * **R2** (M2 → M1): `d ≤ d₀ + ε` and `s_r` directed at the goal, with the angle
//!   tolerance of the ch. 5 remark: `acos(s_r·p_e/‖p_e‖) < ε̄`.
//! * **Guard** (not in the thesis): `d < d₀ − ε` and `ḋ < 0` — below the band that M2
//!   keeps, while approaching; re-enters M2 even when R1 is disarmed (see `reactive_ch5`).

use aviary_interfaces::math::Vec3;

use crate::ch5_params::Ch5Params;
use crate::steering_map::angle_between;

/// R1: `d ≤ C + r1_tolerance` [m] and `ḋ < 0` [m/s].
pub fn r1_fires(params: &Ch5Params, d: f64, d_dot: f64) -> bool {
    d <= params.c + params.r1_tolerance && d_dot < 0.0
}

/// R2: `d ≤ d₀ + ε` [m] and heading angle to the goal `< ε̄` [rad].
pub fn r2_fires(params: &Ch5Params, d: f64, heading_angle: f64) -> bool {
    d <= params.d0 + params.epsilon && heading_angle < params.epsilon_bar
}

/// Guard: `d < d₀ − ε` [m] and `ḋ < 0` [m/s].
pub fn guard_fires(params: &Ch5Params, d: f64, d_dot: f64) -> bool {
    d < params.d0 - params.epsilon && d_dot < 0.0
}

/// `acos(s_r·p_e/‖p_e‖)` [rad] ∈ [0, π]: angle between the unit heading and the goal
/// error; 0 when `p_e = 0` (at the goal every heading counts as directed to it).
pub fn heading_angle_to_goal(heading: &Vec3, p_e: &Vec3) -> f64 {
    angle_between(heading, p_e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn r1_needs_approach_and_threshold() {
        let p = Ch5Params::default();
        assert!(r1_fires(&p, 0.75, -0.1));
        assert!(r1_fires(&p, 0.765, -0.1));
        assert!(r1_fires(&p, 0.3, -0.1));
        assert!(!r1_fires(&p, 0.8, -0.1));
        assert!(!r1_fires(&p, 0.75, 0.1));
        assert!(!r1_fires(&p, 0.75, 0.0));
    }

    #[test]
    fn r2_needs_band_and_heading() {
        let p = Ch5Params::default();
        assert!(r2_fires(&p, 0.55, 0.05));
        assert!(!r2_fires(&p, 0.65, 0.05));
        assert!(!r2_fires(&p, 0.55, 0.2));
        let a = heading_angle_to_goal(&Vec3::x(), &Vec3::new(1.0, 1.0, 0.0));
        assert!((a - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }
}
