//! Obstacle-avoidance law, mode M2 (thesis eq. `equ:ch5:navigationLaw3D`, with the plane
//! of avoidance of ch. 4, eq. `equ:ch4:Pav`).
//!
//! ```text
//! i_Pav = s_r(t_s1) × i_T / ‖·‖          fixed at the switch time t_s1
//! i_n   = i_Pav × s_r                     unit, in P_av, ⟂ s_r, away from the obstacle
//! σ_d   = ḋ + χ(d − d₀)
//! Ω_OA  = −Γ Ω_max tanh(μ σ_d) i_n        (sign: see below)
//! χ(c)  = γ c  if |c| ≤ δ,   ±δγ otherwise
//! ```
//!
//! **Sign.** With `i_n` "directing away from the nearest obstacle" (ch. 4 and ch. 5 text)
//! and `Γ = +1` for an obstacle ahead, the printed law `Ω_OA = +Γ Ω_max tanh(μσ_d) i_n`
//! turns the vehicle *towards* the obstacle when it approaches (`ḋ < 0` ⇒ `σ_d < 0`), and
//! away when it recedes: it drives `σ_d` away from the sliding surface `σ_d = 0` instead of
//! onto it (turning away raises `ḋ`, so `σ̇_d` has the sign of the turn towards `i_n`).
//! Both chapters print the same sign; since `i_n = i_Pav × s_r = i_T − (i_T·s_r)s_r`
//! points to `i_T`, the typo is the sign of the law, and this module applies
//! `Ω_OA = −Γ Ω_max tanh(μσ_d) i_n`. The closed-loop tests in `tests/` fail with the
//! printed sign.
//!
//! **Γ.** Evaluated once at `t_s1` and kept for the manoeuvre, from the thesis's
//! definition (ch. 4, after eq. `equ:ch4:navigationLaw3D`: "`Γ i_n` is always directing
//! away from `O_i`"), shared with ch. 4 ([`crate::avoidance_sign`]): `Γ = +1` when the
//! heading ray meets the obstacle (sensing's `heading_intersects`); otherwise `Γ = +1`
//! if `i_n(t_s1)` already points away from the nearest point, `−1` if it points towards
//! it. Re-evaluating Γ along the manoeuvre would flip the turn each time the obstacle
//! passes abeam, while the side of the obstacle relative to `i_n(t)` does not change as
//! the vehicle follows its boundary. Until 2026-12 this module used the nearest-point rule
//! `Γ = sign((p_n − p_r)·s_r)`, which R1's `ḋ < 0` makes `+1` always, and which turned
//! the vehicle into an obstacle beside the course when `i_T` pointed at it (test
//! `ch4_avoidance_sign::ch5_gamma_turns_away_from_a_cylinder_the_heading_misses`).

use aviary_interfaces::math::Vec3;

use crate::avoidance_sign::avoidance_sign;
use crate::steering_map::{fallback_perpendicular, perpendicular_component};

/// Below this norm the part of `i_T` perpendicular to `s_r(t_s1)` counts as zero: `i_T`
/// is (anti-)parallel to the heading and spans no plane with it.
pub const PLANE_TOLERANCE: f64 = 1e-3;

/// `χ(c)` [m/s]: the saturation of eq. `equ:ch5:navigationLaw3D` — `γ c` for `|c| ≤ δ`,
/// `±δγ` beyond. `c` [m], `γ` [1/s], `δ` [m].
pub fn saturation(c: f64, gamma: f64, delta: f64) -> f64 {
    gamma * c.clamp(-delta, delta)
}

/// Sliding variable `σ_d = ḋ + χ(d − d₀)` [m/s]; `d`, `d₀` [m], `ḋ` [m/s].
pub fn sliding_variable(d: f64, d_dot: f64, d0: f64, gamma: f64, delta: f64) -> f64 {
    d_dot + saturation(d - d0, gamma, delta)
}

/// The direction, ⟂ the unit `heading`, in which the plane of avoidance turns it at the
/// switch (not normalised, non-zero): the part of the safe direction `i_T` (any non-zero
/// length) perpendicular to the heading, `i_T − (i_T·s)s`, which is `i_n` at the switch
/// for both chapters' planes (ch. 5 `i_Pav × s_r`, ch. 4 `a × n_Pav`).
///
/// When `i_T` is (anti-)parallel to the heading (relative perpendicular part ≤
/// [`PLANE_TOLERANCE`], e.g. thesis ch. 5 case 3, `i_T = −x` while flying along `+x`), it
/// is replaced by the projection ⟂ heading of the direction away from the obstacle,
/// `position − nearest` (both [m], world); if that too is parallel (obstacle dead
/// ahead), by the deterministic [`fallback_perpendicular`] (horizontal left of the
/// heading).
pub fn turn_in_plane(
    heading: &Vec3,
    safe_direction: &Vec3,
    position: &Vec3,
    nearest: &Vec3,
) -> Vec3 {
    let i_t = safe_direction
        .try_normalize(0.0)
        .unwrap_or_else(Vec3::zeros);
    let turn = perpendicular_component(heading, &i_t);
    if turn.norm().is_nan() || turn.norm() <= PLANE_TOLERANCE {
        let away = position - nearest;
        let away_perp = perpendicular_component(heading, &away);
        if away_perp.norm() > PLANE_TOLERANCE * away.norm() {
            away_perp
        } else {
            fallback_perpendicular(heading)
        }
    } else {
        turn
    }
}

/// The plane of avoidance `P_av` and the sign `Γ`, both fixed at the switch time `t_s1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AvoidancePlane {
    /// `i_Pav` [-]: unit normal of `P_av`, world ENU.
    pub normal: Vec3,
    /// `Γ` ∈ {+1, −1} [-].
    pub direction_sign: f64,
}

impl AvoidancePlane {
    /// Builds `P_av` at the switch: `i_Pav = s_r × i_T / ‖·‖` from the unit heading
    /// `s_r(t_s1)` and the safe direction `i_T` (any non-zero length); `Γ` (module doc)
    /// from whether the heading ray meets the obstacle, the reference position `p_r` and
    /// the nearest obstacle point (both [m], world).
    ///
    /// When `i_T` is (anti-)parallel to `s_r`, see [`turn_in_plane`].
    pub fn at_switch(
        heading: &Vec3,
        safe_direction: &Vec3,
        position: &Vec3,
        nearest: &Vec3,
        heading_intersects: bool,
    ) -> Self {
        let turn = turn_in_plane(heading, safe_direction, position, nearest);
        let normal = heading.cross(&turn).normalize();
        let plane = Self {
            normal,
            direction_sign: 1.0,
        };
        let i_n = plane.turn_direction(heading);
        Self {
            direction_sign: avoidance_sign(heading_intersects, &i_n, position, nearest),
            ..plane
        }
    }

    /// `i_n = i_Pav × s_r` [-], normalised (unit whenever `s_r ∈ P_av`); zero if `s_r` is
    /// along the normal.
    pub fn turn_direction(&self, heading: &Vec3) -> Vec3 {
        let i_n = self.normal.cross(heading);
        let n = i_n.norm();
        if n > 0.0 {
            i_n / n
        } else {
            Vec3::zeros()
        }
    }

    /// `Ω_OA = −Γ Ω_max tanh(μ σ_d) i_n` [1/s] (sign corrected, see the module doc):
    /// ⟂ `s_r`, in `P_av`, `‖Ω_OA‖ ≤ Ω_max`.
    pub fn rate(&self, heading: &Vec3, sigma_d: f64, omega_max: f64, mu: f64) -> Vec3 {
        self.turn_direction(heading) * (-self.direction_sign * omega_max * (mu * sigma_d).tanh())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturation_is_linear_inside_and_saturates_outside() {
        let (gamma, delta) = (0.5, 0.35);
        for i in -100..=100 {
            let c = f64::from(i) * 0.01;
            let x = saturation(c, gamma, delta);
            if c.abs() <= delta {
                assert!((x - gamma * c).abs() < 1e-15, "c={c}");
            } else {
                assert_eq!(x, delta * gamma * c.signum(), "c={c}");
            }
        }
    }

    #[test]
    fn plane_contains_heading_and_safe_direction() {
        let s = Vec3::x();
        let i_t = Vec3::new(0.0, 2.0, -1.0);
        let plane =
            AvoidancePlane::at_switch(&s, &i_t, &Vec3::zeros(), &Vec3::new(0.75, 0.0, 0.0), true);
        assert!(plane.normal.dot(&s).abs() < 1e-15 && plane.normal.dot(&i_t).abs() < 1e-15);
        assert!((plane.turn_direction(&s) - i_t.normalize()).norm() < 1e-15);
        assert_eq!(plane.direction_sign, 1.0);
    }

    #[test]
    fn parallel_safe_direction_uses_projection_then_fallback() {
        let s = Vec3::x();
        let off =
            AvoidancePlane::at_switch(&s, &-s, &Vec3::zeros(), &Vec3::new(0.7, -0.2, 0.0), false);
        assert!((off.turn_direction(&s) - Vec3::y()).norm() < 1e-12);
        let dead_ahead =
            AvoidancePlane::at_switch(&s, &-s, &Vec3::zeros(), &Vec3::new(0.7, 0.0, 0.0), true);
        assert!((dead_ahead.turn_direction(&s) - Vec3::y()).norm() < 1e-12);
    }

    #[test]
    fn approaching_turns_away_receding_turns_back() {
        // Obstacle ahead and slightly below; safe direction up.
        let s = Vec3::x();
        let p = Vec3::zeros();
        let nearest = Vec3::new(0.75, 0.0, -0.1);
        let plane = AvoidancePlane::at_switch(&s, &Vec3::z(), &p, &nearest, true);
        let away = (p - nearest).normalize();
        let d = (p - nearest).norm();
        // ḋ = V s·(p − n)/d rises when ṡ·(p − n) > 0: the turn must have Ω·(p − n) > 0.
        let approaching = plane.rate(&s, sliding_variable(d, -0.5, 0.5, 0.5, 0.35), 5.0, 5.0);
        assert!(approaching.dot(&away) > 0.0, "{approaching:?}");
        let receding = plane.rate(&s, sliding_variable(d, 0.3, 0.5, 0.5, 0.35), 5.0, 5.0);
        assert!(receding.dot(&away) < 0.0, "{receding:?}");
    }
}
