//! The chapter-4 obstacle-avoidance law, mode M1 (thesis eqs. `equ:ch4:Pav`,
//! `equ:ch4:navigationLaw3D`), in the plane of avoidance fixed at the switch time `τ`.
//!
//! ```text
//! n_Pav = T_i × a(τ) / ‖·‖                 fixed at τ
//! i_n   = a(t) × n_Pav / ‖·‖               unit, in P_av, ⟂ a(t)
//! σ_d   = ḋ + χ(d − d₀)                    (obstacle_avoidance::sliding_variable)
//! V     = V̄
//! u     = −Γ ū sgn(σ_d) i_n                 (sign: see below)
//! ```
//!
//! `a × n_Pav ⟂ a` and `⟂ n_Pav`, so `u ∈ P_av`, `a·u = 0` and `‖u‖ = ū` (or 0 on the
//! surface) to rounding: the law is feasible for eq. `equ:ch4:model3D` as the thesis
//! notes, and a vehicle of that model stays in `P_av` (its heading turns about `n_Pav`).
//!
//! **Sign.** With `∇d = (s − p_n)/d`, `ḋ = V a·∇d` and `σ̇_d = V u·∇d + (terms without
//! u)`. `Γ i_n` points away from the obstacle (`avoidance_sign`), so while the vehicle
//! runs along the boundary `Γ i_n·∇d > 0` and a turn along `+Γ i_n` raises `σ_d`. The
//! printed law `u = +Γ ū sgn(σ_d) i_n` therefore turns *towards* the obstacle while
//! approaching (`σ_d < 0`) and away while receding: `σ_d σ̇_d > 0`, it drives `σ_d`
//! away from the sliding surface `σ_d = 0` that the proof of Theorem 1 (after Matveev
//! et al. 2011) needs to be attractive. Chapter 5 prints the same sign for its twin law
//! and finds the same (`obstacle_avoidance` module doc). This module applies
//! `u = −Γ ū sgn(σ_d) i_n`: `σ_d σ̇_d ≤ −V ū |σ_d| Γ i_n·∇d + …`, the surface is reached,
//! and on it `ḋ = −χ(d − d₀)` brings `d` to `d₀` (at rate `δγ` outside `|d − d₀| ≤ δ`,
//! exponentially with rate `γ` inside).
//!
//! In closed loop the printed sign does not collide at the thesis's values (`C` = 2.5 m
//! ≫ `R_min` = 0.67 m): it swings the heading through the obstacle's silhouette to the
//! far side, where `Γ i_n` points *at* the obstacle and the surface is attractive again.
//! It so passes on the side opposite `T_i` — defeating the choice of `T_i` that selects
//! the path — and contradicts "`Γ i_n` is always directing away from `O_i`"; the test
//! `ch4_law::printed_sign_turns_against_gamma_and_passes_on_the_wrong_side` shows both.
//!
//! `sgn` is the thesis's (`sgn 0 = 0`); in discrete time the law switches `u` between
//! `±ū i_n` from step to step on the surface (chattering of the heading by `ū dt`), the
//! ideal sliding mode's sampled form.

use aviary_interfaces::math::Vec3;

use crate::avoidance_sign::avoidance_sign;
use crate::obstacle_avoidance::turn_in_plane;
use crate::steering_map::fallback_perpendicular;

/// The thesis's `sgn`: `1` for `x > 0`, `−1` for `x < 0`, `0` for `x = 0` (and NaN).
pub fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The plane of avoidance `P_av` (through `s(τ)`) and the sign `Γ`, both fixed at `τ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneOfAvoidance {
    /// `n_Pav = T_i × a(τ)` [-], normalised, world ENU (eq. `equ:ch4:Pav`).
    pub normal: Vec3,
    /// `Γ` ∈ {+1, −1} [-] (`avoidance_sign`).
    pub sign: f64,
}

impl PlaneOfAvoidance {
    /// Builds `P_av` and `Γ` at the switch from the unit heading `a(τ)`, the tangent
    /// `T_i` (any non-zero length), the vehicle position `s(τ)` and nearest obstacle
    /// point `p_n` [m], and whether the heading ray hits the obstacle.
    ///
    /// `n_Pav = T_i × a = T_i⊥ × a` with `T_i⊥ = T_i − (T_i·a)a` =
    /// `obstacle_avoidance::turn_in_plane`, which also handles a tangent (anti-)parallel
    /// to the heading (no plane: the part ⟂ `a` of `s − p_n`, then a deterministic
    /// fallback); `i_n(τ) = a × n_Pav` is then `T_i⊥/‖T_i⊥‖`.
    pub fn at_switch(
        heading: &Vec3,
        tangent: &Vec3,
        position: &Vec3,
        nearest: &Vec3,
        heading_intersects: bool,
    ) -> Self {
        let turn = turn_in_plane(heading, tangent, position, nearest);
        Self {
            normal: turn.cross(heading).normalize(),
            sign: avoidance_sign(heading_intersects, &turn, position, nearest),
        }
    }

    /// `i_n(t) = a(t) × n_Pav / ‖·‖` [-]: unit, ⟂ `a` and `n_Pav`. When the heading is
    /// along `n_Pav` (never for a vehicle of eq. `equ:ch4:model3D` flying this law, whose
    /// heading stays in `P_av`), the plane gives no direction and the deterministic
    /// `fallback_perpendicular(a)` is used.
    pub fn turn_direction(&self, heading: &Vec3) -> Vec3 {
        heading
            .cross(&self.normal)
            .try_normalize(0.0)
            .unwrap_or_else(|| fallback_perpendicular(heading))
    }

    /// `u = −Γ ū sgn(σ_d) i_n(t)` [1/s] (sign corrected, see the module doc), from the
    /// unit heading, `σ_d` [m/s] and `ū` [rad/s]: ⟂ `a`, in `P_av`, `‖u‖ ∈ {0, ū}`.
    pub fn turn_rate(&self, heading: &Vec3, sigma_d: f64, u_bar: f64) -> Vec3 {
        self.turn_direction(heading) * (-self.sign * u_bar * sgn(sigma_d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_contains_heading_and_tangent_and_i_n_points_to_the_tangent() {
        let a = Vec3::x();
        let t = Vec3::new(0.9, 0.4, -0.2);
        let p =
            PlaneOfAvoidance::at_switch(&a, &t, &Vec3::zeros(), &Vec3::new(3.0, 0.0, 0.0), true);
        assert!(p.normal.dot(&a).abs() < 1e-15 && p.normal.dot(&t).abs() < 1e-15);
        assert!((p.normal - t.cross(&a).normalize()).norm() < 1e-15);
        let i_n = p.turn_direction(&a);
        assert!(i_n.dot(&a).abs() < 1e-15 && (i_n.norm() - 1.0).abs() < 1e-15);
        assert!(i_n.dot(&t) > 0.0);
        assert_eq!(p.sign, 1.0);
    }

    #[test]
    fn law_is_feasible_and_zero_on_the_surface() {
        let a = Vec3::new(0.6, 0.0, 0.8);
        let p = PlaneOfAvoidance::at_switch(
            &a,
            &Vec3::y(),
            &Vec3::zeros(),
            &Vec3::new(1.0, 0.5, 1.0),
            true,
        );
        for sigma in [-2.0, -1e-9, 0.3] {
            let u = p.turn_rate(&a, sigma, 1.5);
            assert!(u.dot(&a).abs() < 1e-15 && u.dot(&p.normal).abs() < 1e-15);
            assert!((u.norm() - 1.5).abs() < 1e-15);
        }
        assert_eq!(p.turn_rate(&a, 0.0, 1.5), Vec3::zeros());
        assert_eq!(
            (sgn(2.0), sgn(-0.1), sgn(0.0), sgn(f64::NAN)),
            (1.0, -1.0, 0.0, 0.0)
        );
    }

    #[test]
    fn approaching_turns_away_receding_turns_back() {
        // Sphere ahead-below; heading hits it; T_i over its top edge.
        let a = Vec3::x();
        let s = Vec3::zeros();
        let nearest = Vec3::new(2.0, 0.0, -0.3);
        let p = PlaneOfAvoidance::at_switch(&a, &Vec3::new(1.0, 0.0, 0.4), &s, &nearest, true);
        let grad = (s - nearest).normalize();
        // σ̇ has the sign of u·∇d: the law must drive σ towards 0.
        let approaching = p.turn_rate(&a, -0.5, 1.5);
        assert!(approaching.dot(&grad) > 0.0, "{approaching:?}");
        let receding = p.turn_rate(&a, 0.2, 1.5);
        assert!(receding.dot(&grad) < 0.0, "{receding:?}");
    }

    #[test]
    fn tangent_along_the_heading_still_spans_a_plane() {
        let a = Vec3::x();
        let p = PlaneOfAvoidance::at_switch(
            &a,
            &(a * 2.0),
            &Vec3::zeros(),
            &Vec3::new(2.0, -0.5, 0.0),
            false,
        );
        assert!((p.normal.norm() - 1.0).abs() < 1e-15 && p.normal.dot(&a).abs() < 1e-15);
        // The turn is then away from the obstacle (+y) whatever Γ's case.
        let away = p.turn_direction(&a) * p.sign;
        assert!(away.dot(&Vec3::y()) > 0.99, "{away:?}");
    }
}
