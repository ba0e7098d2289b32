//! The sign `Γ` of the obstacle-avoidance laws (thesis ch. 4, text after eq.
//! `equ:ch4:navigationLaw3D`; ch. 5 eq. `equ:ch5:navigationLaw3D` uses the same `Γ`).
//!
//! The thesis: "`Γ = 1` if `a(τ)` intersects with `O_i`, and `Γ = −1` otherwise. These
//! choices are made to ensure that `Γ i_n` is always directing away from `O_i`." The
//! second sentence is the definition; the first is how it comes out for the tangent of
//! minimal angle. Here `Γ` is chosen so that the defining property holds in every case.
//!
//! **Definition** ("`Γ i_n(τ)` points away from `O_i`"): turning the heading `a(τ)`
//! within the plane of avoidance towards `Γ i_n(τ)` turns it off the obstacle —
//!
//! 1. *the heading ray `s + t a(τ)`, `t > 0`, hits `O_i`*: the turn leads out of the
//!    obstacle's silhouette through the edge that the tangent `T_i` grazes,
//!    `Γ i_n(τ)·T_i > 0`. Since `i_n(τ) = a × (T_i × a) = T_i − (T_i·a)a` (the part of
//!    `T_i` ⟂ `a`), `i_n(τ)·T_i = ‖i_n(τ)‖² > 0`: **`Γ = +1`**, as printed;
//! 2. *the ray misses `O_i`*: the turn moves the heading away from the obstacle,
//!    `Γ i_n(τ)·(s − p_n) > 0` with `p_n` the nearest obstacle point — a turn along
//!    `Γ i_n` makes `ḋ` grow (`∇d = (s − p_n)/d`), i.e. it widens the miss. **`Γ = +1`
//!    if `i_n(τ)·(s − p_n) > 0`, else `−1`.** For the tangent of minimal angle (and any
//!    tangent of an obstacle that does not wrap round behind the vehicle) `i_n(τ)`
//!    points towards `O_i`, so this is the printed `Γ = −1`; when `i_n(τ)` already
//!    points away (a safe direction that is not such a tangent, or an obstacle beside
//!    and behind the vehicle) the printed `−1` would turn the vehicle into the obstacle
//!    and this gives `+1`. A tie (`i_n ⟂ ∇d`, the turn leaves `ḋ` unchanged to first
//!    order) takes the printed `−1`.
//!
//! Case 1 is not the gradient rule of case 2 (a tangent on the far edge of the
//! silhouette can have `i_n·∇d < 0`: the turn towards it first points the heading
//! deeper into the obstacle before it clears that edge); it cannot be decided from `p_n`
//! alone, which is why sensing reports whether the heading ray hits its fitted obstacle.
//!
//! Both chapters use it at their switch (`AvoidancePlane::at_switch`,
//! `PlaneOfAvoidance::at_switch`). Chapter 5's former nearest-point rule `Γ =
//! sign((p_n − p_r)·s_r)` (the obstacle is ahead) is case 1 only when the heading hits
//! the obstacle: for a heading that misses an obstacle beside the course, with a safe
//! direction towards it, it gives `+1` and turns into it (test
//! `ch4_avoidance_sign::ch5_gamma_turns_away_from_a_cylinder_the_heading_misses`).

use aviary_interfaces::math::Vec3;

/// `Γ` ∈ {+1, −1} [-] of the module doc, evaluated at the switch time `τ`:
/// `heading_intersects` — whether the ray `s + t a(τ)`, `t > 0`, hits the obstacle;
/// `turn_direction` — `i_n(τ)` (any length; its sign matters); `position` `s(τ)` and
/// `nearest` `p_n` [m], world.
pub fn avoidance_sign(
    heading_intersects: bool,
    turn_direction: &Vec3,
    position: &Vec3,
    nearest: &Vec3,
) -> f64 {
    if heading_intersects || turn_direction.dot(&(position - nearest)) > 0.0 {
        1.0
    } else {
        -1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hit_is_plus_one_whatever_the_turn() {
        let s = Vec3::zeros();
        let nearest = Vec3::new(2.0, 0.5, 0.0);
        for turn in [Vec3::y(), -Vec3::y(), Vec3::z()] {
            assert_eq!(avoidance_sign(true, &turn, &s, &nearest), 1.0);
        }
    }

    #[test]
    fn miss_turns_away_from_the_nearest_point() {
        let s = Vec3::zeros();
        // Obstacle ahead-left: turning left (+y) is towards it.
        let nearest = Vec3::new(2.0, 0.5, 0.0);
        assert_eq!(avoidance_sign(false, &Vec3::y(), &s, &nearest), -1.0);
        assert_eq!(avoidance_sign(false, &-Vec3::y(), &s, &nearest), 1.0);
        for turn in [Vec3::y(), -Vec3::y(), Vec3::new(0.3, -0.8, 0.2)] {
            let g = avoidance_sign(false, &turn, &s, &nearest);
            assert!((turn * g).dot(&(s - nearest)) > 0.0, "{turn:?}");
        }
        // Tie: the printed −1.
        assert_eq!(avoidance_sign(false, &Vec3::z(), &s, &nearest), -1.0);
    }
}
