//! Mode-switching rules R1 and R2 (thesis ch. 4 §"Strategy" and ch. 5 §5.4, both after
//! Matveev et al. 2011), as pure predicates on plain numbers; the state that makes them
//! events lives in `reactive_ch5` and `reactive_ch4`.
//!
//! The two chapters number the modes the other way round (ch. 5: M1 pure pursuit, M2
//! obstacle avoidance; ch. 4: M1 obstacle avoidance, M2 pure pursuit); the rules are the
//! same:
//!
//! * **R1** (pursuit → avoidance): `d(τ) = C` and `ḋ(τ) < 0`, checked with a tolerance
//!   (ch. 5 remark): `d ≤ C + tol` and `ḋ < 0`.
//! * **R2** (avoidance → pursuit): `d ≤ d₀ + ε` and the heading (`s_r` in ch. 5, `a` in
//!   ch. 4) directed at the goal, with the angle tolerance of the ch. 5 remark:
//!   `acos(heading·p_e/‖p_e‖) < ε̄`.
//! * **Guard** (not in the thesis): `d < d₀ − ε` and `ḋ < 0` — below the band that the
//!   avoidance law keeps, while approaching; re-enters avoidance even when R1 is
//!   disarmed (see `reactive_ch5`).

use aviary_interfaces::math::Vec3;

use crate::ch5_params::Ch5Params;
use crate::steering_map::angle_between;

/// The thresholds of R1, R2 and the guard (thesis names). `Copy`; the parameter structs
/// of each chapter validate them (`C > d₀ + ε`, `ε < d₀`, …).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwitchingRules {
    /// `C` [m]: R1 threshold distance.
    pub c: f64,
    /// R1 tolerance [m]: R1 fires for `d ≤ C + r1_tolerance`.
    pub r1_tolerance: f64,
    /// `d₀` [m]: desired distance of the avoidance law.
    pub d0: f64,
    /// `ε` [m]: R2 band `d ≤ d₀ + ε`, guard band `d < d₀ − ε`.
    pub epsilon: f64,
    /// `ε̄` [rad]: R2 heading tolerance.
    pub epsilon_bar: f64,
}

impl SwitchingRules {
    /// R1: `d ≤ C + r1_tolerance` [m] and `ḋ < 0` [m/s].
    pub fn r1_fires(&self, d: f64, d_dot: f64) -> bool {
        d <= self.c + self.r1_tolerance && d_dot < 0.0
    }

    /// R2: `d ≤ d₀ + ε` [m] and heading angle to the goal `< ε̄` [rad].
    pub fn r2_fires(&self, d: f64, heading_angle: f64) -> bool {
        d <= self.d0 + self.epsilon && heading_angle < self.epsilon_bar
    }

    /// Guard: `d < d₀ − ε` [m] and `ḋ < 0` [m/s].
    pub fn guard_fires(&self, d: f64, d_dot: f64) -> bool {
        d < self.d0 - self.epsilon && d_dot < 0.0
    }
}

impl From<&Ch5Params> for SwitchingRules {
    fn from(p: &Ch5Params) -> Self {
        Self {
            c: p.c,
            r1_tolerance: p.r1_tolerance,
            d0: p.d0,
            epsilon: p.epsilon,
            epsilon_bar: p.epsilon_bar,
        }
    }
}

/// `acos(heading·p_e/‖p_e‖)` [rad] ∈ [0, π]: angle between the unit heading and the goal
/// error; 0 when `p_e = 0` (at the goal every heading counts as directed to it).
pub fn heading_angle_to_goal(heading: &Vec3, p_e: &Vec3) -> f64 {
    angle_between(heading, p_e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn r1_needs_approach_and_threshold() {
        let p = SwitchingRules::from(&Ch5Params::default());
        assert!(p.r1_fires(0.75, -0.1));
        assert!(p.r1_fires(0.765, -0.1));
        assert!(p.r1_fires(0.3, -0.1));
        assert!(!p.r1_fires(0.8, -0.1));
        assert!(!p.r1_fires(0.75, 0.1));
        assert!(!p.r1_fires(0.75, 0.0));
    }

    #[test]
    fn r2_needs_band_and_heading() {
        let p = SwitchingRules::from(&Ch5Params::default());
        assert!(p.r2_fires(0.55, 0.05));
        assert!(!p.r2_fires(0.65, 0.05));
        assert!(!p.r2_fires(0.55, 0.2));
        let a = heading_angle_to_goal(&Vec3::x(), &Vec3::new(1.0, 1.0, 0.0));
        assert!((a - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }
}
