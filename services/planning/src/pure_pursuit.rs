//! Pure-pursuit guidance law, mode M1 (thesis eqs. `equ:ch5:err_goal`, `equ:ch5:V0`,
//! `equ:ch5:u_pp`).
//!
//! ```text
//! p_e  = p_goal − p_r
//! V₀   = V̄ tanh(μ ‖p_e‖)
//! Ω_PP = Ω_max F(s_r, p_e)
//! ```

use aviary_interfaces::math::Vec3;

use crate::steering_map::{angle_between, fallback_perpendicular, steering_map};

/// `p_e = p_goal − p_r` [m], world ENU (eq. `equ:ch5:err_goal`).
pub fn goal_error(goal: &Vec3, position: &Vec3) -> Vec3 {
    goal - position
}

/// `V₀ = V̄ tanh(μ‖p_e‖)` [m/s] (eq. `equ:ch5:V0`): the cruise speed `V̄` [m/s], tapering to
/// zero at the goal; shared by both modes.
pub fn desired_speed(v_bar: f64, mu: f64, p_e: &Vec3) -> f64 {
    v_bar * (mu * p_e.norm()).tanh()
}

/// `Ω_PP = Ω_max F(s_r, p_e)` [1/s] (eq. `equ:ch5:u_pp`), held over a step of `dt` [s]:
/// perpendicular to `s_r`, norm ≤ `Ω_max`.
///
/// * Discrete time: `F` is discontinuous at `s_r ∥ p_e` (a sliding mode on the heading).
///   Held for a whole step, `‖Ω‖ = Ω_max` would overshoot the goal direction and then
///   chatter around it by ±Ω_max·dt (0.05 rad and a ±V·Ω_max = 2.5 m/s² `a_r` at the ch. 5
///   values). The norm is therefore limited to `min(Ω_max, θ/dt)`, θ the angle from `s_r`
///   to `p_e`: the step ends on the goal direction instead of past it (the discrete
///   equivalent of the sliding motion; identical to the thesis law while θ ≥ Ω_max·dt).
///   A non-finite or non-positive `dt` applies the unlimited law.
/// * `F` is also zero when the goal lies exactly *behind* (`s_r = −p_e/‖p_e‖`), an
///   unstable equilibrium the law would never leave; there the turn takes the
///   deterministic [`fallback_perpendicular`] direction.
pub fn pure_pursuit_rate(omega_max: f64, heading: &Vec3, p_e: &Vec3, dt: f64) -> Vec3 {
    let mut f = steering_map(heading, p_e);
    if f == Vec3::zeros() && heading.dot(p_e) < 0.0 {
        f = fallback_perpendicular(heading);
    }
    let rate = if dt.is_finite() && dt > 0.0 {
        omega_max.min(angle_between(heading, p_e) / dt)
    } else {
        omega_max
    };
    f * rate
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_tapers_at_goal() {
        assert_eq!(desired_speed(0.5, 5.0, &Vec3::zeros()), 0.0);
        assert!((desired_speed(0.5, 5.0, &Vec3::new(6.0, 0.0, 0.0)) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn goal_behind_still_turns() {
        let omega = pure_pursuit_rate(5.0, &Vec3::x(), &Vec3::new(-3.0, 0.0, 0.0), 0.01);
        assert!((omega.norm() - 5.0).abs() < 1e-12 && omega.dot(&Vec3::x()).abs() < 1e-12);
        let ahead = pure_pursuit_rate(5.0, &Vec3::x(), &Vec3::new(3.0, 0.0, 0.0), 0.01);
        assert_eq!(ahead, Vec3::zeros());
    }

    #[test]
    fn last_step_lands_on_the_goal_direction() {
        let p_e = Vec3::new(1.0, 0.02, 0.0);
        let theta = p_e.y.atan2(p_e.x);
        let omega = pure_pursuit_rate(5.0, &Vec3::x(), &p_e, 0.01);
        assert!((omega.norm() - theta / 0.01).abs() < 1e-9 && omega.y > 0.0);
        let far = pure_pursuit_rate(5.0, &Vec3::x(), &Vec3::new(1.0, 1.0, 0.0), 0.01);
        assert!((far.norm() - 5.0).abs() < 1e-12);
    }
}
