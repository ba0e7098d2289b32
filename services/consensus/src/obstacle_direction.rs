//! The safe direction `n_iO` of the obstacle force (thesis eq. `equ:ch8:obs_gradient`:
//! "a unit vector directing towards a safe direction away from a nearby obstacle"; the
//! simulations used "a vortex field around the obstacle").
//!
//! # The choice made here
//!
//! The thesis gives no formula. A pure tangential vortex (`n_iO ⟂ (q_i − q*)`) does not
//! work with the null-space priority (eq. `equ:ch8:nsbEq`): `f_OA` is the top task, so
//! only the goal force's component along `n_iO` is removed, and its radial part
//! (pointing into the obstacle when the goal lies behind it) survives the projection
//! and drives the agent in. So `n_iO` is taken half away, half around:
//!
//! ```text
//! n_away = (q_i − q*)/‖q_i − q*‖
//! t      = unit( n_iG − (n_iG·n_away) n_away )     (goal direction, ⟂ n_away)
//! n_iO   = (n_away + t)/‖n_away + t‖               (45° between away and around)
//! ```
//!
//! The radial component of `f_OA` is then `k_O Γ_O/√2 ≥ k_O/(2√2)` in the critical
//! region, which outweighs what the projection leaves of the goal force's inward part
//! (`≤ k_G/2`) for the thesis gains (`k_O = 1`, `k_G = 0.5`); the tangential part
//! steers the agent around the obstacle on the goal's side.
//!
//! Fallbacks when `t` is undefined (goal straight ahead through the obstacle or
//! straight behind, or no goal direction): the agent's heading `r_i` made ⟂ `n_away`,
//! then a fixed perpendicular (`n_away × e_z`, or `× e_x` when `n_away` is vertical; in
//! the plane, `n_away` turned +90° about `e_z`). When `q_i = q*` (no away direction) the
//! away direction is `−r_i` (back off along the heading), then `e_z` (`e_x` in the
//! plane). The result is always a unit vector.

use aviary_interfaces::math::Vec3;

use crate::orientation::Dims;
use crate::potentials::DEGENERATE_NORM;

/// Unit of the component of `v` perpendicular to the unit `n`, if it is not tiny.
fn perpendicular_unit(v: Vec3, n: Vec3) -> Option<Vec3> {
    let p = v - n * n.dot(&v);
    let len = p.norm();
    (len.is_finite() && len > 1e-9 * (1.0 + v.norm())).then(|| p / len)
}

fn unit(v: Vec3) -> Option<Vec3> {
    let len = v.norm();
    (len.is_finite() && len > DEGENERATE_NORM).then(|| v / len)
}

/// `n_iO` (see the module doc). `away` = `q_i − q*` [m]; `goal_direction` = `n_iG`
/// (unit or 0); `heading` = `r_i(Θ_i)` (unit). In the plane (`Dims::Two`) the inputs'
/// z components are ignored and the result has z = 0.
pub fn obstacle_direction(away: Vec3, goal_direction: Vec3, heading: Vec3, dims: Dims) -> Vec3 {
    let flat = |v: Vec3| dims.project(v);
    let (away, goal_direction, heading) = (flat(away), flat(goal_direction), flat(heading));
    let fallback_away = match dims {
        Dims::Two => Vec3::x(),
        Dims::Three => Vec3::z(),
    };
    let n_away = unit(away)
        .or_else(|| unit(-heading))
        .unwrap_or(fallback_away);
    let fixed = match dims {
        Dims::Two => Vec3::new(-n_away.y, n_away.x, 0.0),
        Dims::Three => unit(n_away.cross(&Vec3::z()))
            .or_else(|| unit(n_away.cross(&Vec3::x())))
            .unwrap_or(Vec3::y()),
    };
    let t = perpendicular_unit(goal_direction, n_away)
        .or_else(|| perpendicular_unit(heading, n_away))
        .unwrap_or(fixed);
    // n_away ⟂ t, both unit: the sum has norm √2.
    (n_away + t) / std::f64::consts::SQRT_2
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn random_unit(rng: &mut Pcg64) -> Vec3 {
        loop {
            let v = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            if v.norm() > 0.1 && v.norm() < 1.0 {
                return v.normalize();
            }
        }
    }

    #[test]
    fn unit_half_away_half_around_in_3d_and_2d() {
        let mut rng = Pcg64::seed_from_u64(20);
        for case in 0..20000 {
            let dims = if case % 2 == 0 {
                Dims::Three
            } else {
                Dims::Two
            };
            let scale = rng.random_range(0.01..20.0);
            let mut away = random_unit(&mut rng) * scale;
            let mut goal = random_unit(&mut rng);
            let mut heading = random_unit(&mut rng);
            // Degenerate cases: goal exactly behind/ahead, heading along the axis, q = q*.
            match case % 7 {
                0 => goal = -away.normalize(),
                1 => goal = away.normalize(),
                2 => {
                    goal = -away.normalize();
                    heading = -away.normalize();
                }
                3 => goal = Vec3::zeros(),
                4 => away = Vec3::zeros(),
                5 => {
                    away = Vec3::zeros();
                    heading = Vec3::z();
                }
                _ => {}
            }
            let n = obstacle_direction(away, goal, heading, dims);
            assert!((n.norm() - 1.0).abs() < 1e-12, "case {case}: {n:?}");
            if dims == Dims::Two {
                assert_eq!(n.z, 0.0);
            }
            let flat_away = dims.project(away);
            if flat_away.norm() > 1e-9 {
                // 45° from the away direction: cos = 1/√2 (a positive away component,
                // and as much around as away).
                let c = n.dot(&flat_away.normalize());
                assert!(
                    (c - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9,
                    "case {case}: {c}"
                );
            }
        }
    }

    #[test]
    fn turns_towards_the_goal_side() {
        // Obstacle below-left, goal up-right: the tangential part leans to the goal.
        let away = Vec3::new(1.0, 0.0, 0.0);
        let goal = Vec3::new(-0.6, 0.8, 0.0);
        let n = obstacle_direction(away, goal, Vec3::x(), Dims::Three);
        assert!(n.y > 0.0 && n.x > 0.0);
        assert!((n - Vec3::new(1.0, 1.0, 0.0).normalize()).norm() < 1e-12);
    }

    #[test]
    fn non_finite_inputs_give_a_unit_vector() {
        let nan = Vec3::new(f64::NAN, 0.0, 0.0);
        let inf = Vec3::new(f64::INFINITY, 1.0, 0.0);
        for dims in [Dims::Two, Dims::Three] {
            for (a, g, h) in [
                (nan, nan, nan),
                (inf, nan, Vec3::x()),
                (Vec3::x(), inf, nan),
            ] {
                let n = obstacle_direction(a, g, h, dims);
                assert!((n.norm() - 1.0).abs() < 1e-12, "{n:?}");
            }
        }
    }
}
