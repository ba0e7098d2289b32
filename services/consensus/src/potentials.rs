//! The scalar errors and potential-based forces of the aggregate potential (thesis ch8,
//! eqs. `equ:ch8:error_formation`–`equ:ch8:error_obs_avoid`, `equ:ch8:U_i_ca`,
//! `equ:ch8:sep_gradient`, `equ:ch8:goal_gradient`, `equ:ch8:obs_gradient`).
//!
//! All positions are world ENU [m]; the forces are dimensionless "accelerations per
//! gain" scaled by the gains `k_ij`, `k_G`, `k_O` (the law uses them as [m/s²]).
//!
//! # The `½` of `U_{i,α}`
//!
//! Eq. `equ:ch8:U_i_ca` writes `U_{i,α} = ½ Σ_{j∈N_i} k_ij ln cosh(q_ij)` and calls
//! `f_{i,α} = Σ_j k_ij tanh(q_ij) n_ij` its negative gradient. Taken literally,
//! `−∇_{q_i} U_{i,α} = ½ f_{i,α}`. The `½` is the pair-sharing factor: with symmetric
//! neighbourhoods each pair `{i, j}` appears in both `U_i` and `U_j`, so the total
//! `U_α = Σ_k U_{k,α}` (the form of eq. `equ:ch8:WCor`) has `−∇_{q_i} U_α = f_{i,α}`,
//! which is what the Lyapunov derivative eq. `equ:ch8:Wdot` needs. This module keeps
//! the printed `½` in [`separation_potential`] (so `Σ_i U_i` is the total) and the
//! printed force in [`separation_force`]; the tests check the force against the
//! gradient of the total.
//!
//! # Degenerate directions
//!
//! A unit vector `n = d/‖d‖` is defined as `0` when `‖d‖ ≤` [`DEGENERATE_NORM`]: two
//! coincident agents exert no separation force on each other (there is no direction
//! to push along), so the force stays finite and NaN-free. The same rule applies to
//! `n_iG` at the goal centre, where `Γ_G` is ≈ 0 anyway.

use aviary_interfaces::math::Vec3;

use crate::region_function::{region, region_integral};

/// Below this norm [m, or force units] a vector has no direction (its unit vector is
/// taken as `0`).
pub const DEGENERATE_NORM: f64 = 1e-12;

/// `d/‖d‖`, or `0` when `‖d‖ ≤` [`DEGENERATE_NORM`] (or `d` is not finite).
pub fn unit_or_zero(d: Vec3) -> Vec3 {
    let n = d.norm();
    if n.is_finite() && n > DEGENERATE_NORM {
        d / n
    } else {
        Vec3::zeros()
    }
}

/// `ln cosh x`, stable for large `|x|`: `|x| + ln(1 + e^{−2|x|}) − ln 2` (never
/// overflows; exact to rounding near 0 too, where it is ≈ x²/2).
pub fn ln_cosh(x: f64) -> f64 {
    let a = x.abs();
    if a < 1e-4 {
        // Taylor: x²/2 − x⁴/12 (the closed form cancels catastrophically here).
        let x2 = x * x;
        return 0.5 * x2 - x2 * x2 / 12.0;
    }
    a + (-2.0 * a).exp().ln_1p() - std::f64::consts::LN_2
}

/// `q_ij = ‖q_i − q_j‖ − d_ij` (eq. `equ:ch8:error_formation`) [m].
pub fn formation_error(q_i: Vec3, q_j: Vec3, d_ij: f64) -> f64 {
    (q_i - q_j).norm() - d_ij
}

/// `q_iG = ‖q_i − q_G‖` (eq. `equ:ch8:error_goal`) [m].
pub fn goal_error(q_i: Vec3, q_g: Vec3) -> f64 {
    (q_i - q_g).norm()
}

/// `q_iO = ‖q_i − q*‖` (eq. `equ:ch8:error_obs_avoid`) [m], `q*` the closest obstacle
/// point.
pub fn obstacle_error(q_i: Vec3, q_star: Vec3) -> f64 {
    (q_i - q_star).norm()
}

/// `U_{i,α} = ½ Σ_{j∈N_i} k_ij ln cosh(q_ij)` (eq. `equ:ch8:U_i_ca`), agent `i`'s share
/// of the pair potentials (see the module doc for the `½`).
pub fn separation_potential(q_i: Vec3, neighbours: &[Vec3], k_ij: f64, d_ij: f64) -> f64 {
    neighbours
        .iter()
        .map(|&q_j| 0.5 * k_ij * ln_cosh(formation_error(q_i, q_j, d_ij)))
        .sum()
}

/// `f_{i,α} = Σ_{j∈N_i} k_ij tanh(q_ij) n_ij` (eq. `equ:ch8:sep_gradient`), with
/// `n_ij = (q_j − q_i)/‖q_j − q_i‖` (0 for coincident agents). Attractive when an
/// agent is farther than `d_ij`, repulsive when closer; `‖f_{i,α}‖ ≤ |N_i| k_ij`.
/// Neighbours are summed in slice order (callers sort them for bit-reproducibility).
pub fn separation_force(q_i: Vec3, neighbours: &[Vec3], k_ij: f64, d_ij: f64) -> Vec3 {
    neighbours.iter().fold(Vec3::zeros(), |acc, &q_j| {
        let d = q_j - q_i;
        acc + k_ij * (d.norm() - d_ij).tanh() * unit_or_zero(d)
    })
}

/// `U_{i,G} = k_G ∫Γ = (k_G/(2γ)) ln(1 + exp(2γ z))` with `z = ‖q_i − q_G‖ − R_G` (the
/// potential whose negative gradient is eq. `equ:ch8:goal_gradient`; ≈ 0 deep inside
/// the goal region, ≈ `k_G z` far outside).
pub fn goal_potential(q_i: Vec3, q_g: Vec3, r_g: f64, k_g: f64, gamma: f64) -> f64 {
    k_g * region_integral(goal_error(q_i, q_g) - r_g, gamma)
}

/// `f_{i,G} = k_G Γ_G n_iG` (eq. `equ:ch8:goal_gradient`), `Γ_G = Γ(‖q_i − q_G‖ − R_G)`
/// (eq. `equ:regionFunction`), `n_iG = (q_G − q_i)/‖q_G − q_i‖` (0 at the centre).
/// `‖f_{i,G}‖ < k_G`.
pub fn goal_force(q_i: Vec3, q_g: Vec3, r_g: f64, k_g: f64, gamma: f64) -> Vec3 {
    let d = q_g - q_i;
    k_g * region(d.norm() - r_g, gamma) * unit_or_zero(d)
}

/// `f_{i,O} = k_O Γ_O n_iO` (eq. `equ:ch8:obs_gradient`), `Γ_O = Γ(C − ‖q_i − q*‖)`
/// (eq. `equ:regionFunction`): ≈ `k_O` close to the obstacle, `k_O/2` at the edge of the
/// critical region. `direction` is the unit `n_iO` (see
/// [`crate::obstacle_direction`]); `distance` is `‖q_i − q*‖` [m]. `‖f_{i,O}‖ < k_O`.
pub fn obstacle_force(distance: f64, c: f64, k_o: f64, gamma: f64, direction: Vec3) -> Vec3 {
    k_o * region(c - distance, gamma) * direction
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn random_point(rng: &mut Pcg64, half: f64) -> Vec3 {
        Vec3::new(
            rng.random_range(-half..half),
            rng.random_range(-half..half),
            rng.random_range(-half..half),
        )
    }

    /// Central-difference gradient of `f` at `q`.
    fn gradient(f: impl Fn(Vec3) -> f64, q: Vec3, h: f64) -> Vec3 {
        let mut g = Vec3::zeros();
        for k in 0..3 {
            let mut e = Vec3::zeros();
            e[k] = h;
            g[k] = (f(q + e) - f(q - e)) / (2.0 * h);
        }
        g
    }

    #[test]
    fn ln_cosh_is_stable_and_accurate() {
        let mut rng = Pcg64::seed_from_u64(10);
        for _ in 0..5000 {
            let x: f64 = rng.random_range(-15.0..15.0);
            let reference = x.cosh().ln();
            assert!((ln_cosh(x) - reference).abs() <= 1e-13 * (1.0 + reference.abs()));
        }
        assert!((ln_cosh(1e300) - (1e300 - std::f64::consts::LN_2)).abs() <= 1e285);
        assert!(ln_cosh(-1e6).is_finite());
        assert_eq!(ln_cosh(0.0), 0.0);
        // d/dx ln cosh = tanh.
        for _ in 0..2000 {
            let x: f64 = rng.random_range(-40.0..40.0);
            let h = 1e-6;
            let fd = (ln_cosh(x + h) - ln_cosh(x - h)) / (2.0 * h);
            assert!((fd - x.tanh()).abs() < 1e-7, "x={x}");
        }
    }

    /// `f_{i,α}` is the negative gradient w.r.t. `q_i` of the total `U_α = Σ_k U_{k,α}`
    /// over all-to-all neighbourhoods (see the module doc), i.e. of `2 U_{i,α}` plus
    /// the terms of the others that contain `q_i`.
    #[test]
    fn separation_force_is_minus_the_gradient_of_the_total_potential() {
        let mut rng = Pcg64::seed_from_u64(11);
        for _ in 0..500 {
            let n = rng.random_range(2..7);
            let q: Vec<Vec3> = (0..n).map(|_| random_point(&mut rng, 10.0)).collect();
            let k_ij = rng.random_range(0.1..2.0);
            let d_ij = rng.random_range(0.5..8.0);
            let i = rng.random_range(0..n);
            // Keep the agents apart (the gradient is singular at coincidence).
            if (0..n).any(|a| (0..a).any(|b| (q[a] - q[b]).norm() < 0.1)) {
                continue;
            }
            let total = |q: &[Vec3]| -> f64 {
                (0..q.len())
                    .map(|a| {
                        let others: Vec<Vec3> =
                            (0..q.len()).filter(|&b| b != a).map(|b| q[b]).collect();
                        separation_potential(q[a], &others, k_ij, d_ij)
                    })
                    .sum()
            };
            let others: Vec<Vec3> = (0..n).filter(|&b| b != i).map(|b| q[b]).collect();
            let f = separation_force(q[i], &others, k_ij, d_ij);
            let qi = q[i];
            let g = gradient(
                |x| {
                    let mut moved = q.clone();
                    moved[i] = x;
                    total(&moved)
                },
                qi,
                1e-6,
            );
            assert!((f + g).norm() < 1e-6, "f={f:?} −∇U={:?}", -g);
            // The printed per-agent U_{i,α} has half that gradient.
            let g_i = gradient(|x| separation_potential(x, &others, k_ij, d_ij), qi, 1e-6);
            assert!((f + 2.0 * g_i).norm() < 1e-6);
        }
    }

    #[test]
    fn separation_force_is_bounded_and_points_the_right_way() {
        let mut rng = Pcg64::seed_from_u64(12);
        for _ in 0..2000 {
            let n = rng.random_range(0..10);
            let qi = random_point(&mut rng, 20.0);
            let others: Vec<Vec3> = (0..n).map(|_| random_point(&mut rng, 20.0)).collect();
            let k_ij = rng.random_range(0.01..3.0);
            let d_ij = rng.random_range(0.5..10.0);
            let f = separation_force(qi, &others, k_ij, d_ij);
            assert!(f.norm() <= n as f64 * k_ij * (1.0 + 1e-12));
            if n == 1 {
                // A single neighbour: attractive beyond d_ij, repulsive inside.
                let toward = (others[0] - qi).dot(&f);
                let q01 = formation_error(qi, others[0], d_ij);
                assert!(toward * q01 >= 0.0);
            }
        }
    }

    #[test]
    fn coincident_agents_give_a_finite_force() {
        let q = Vec3::new(3.0, -2.0, 7.0);
        let f = separation_force(q, &[q, q, q + Vec3::new(10.0, 0.0, 0.0)], 0.6, 5.0);
        assert!(f.iter().all(|x| x.is_finite()));
        // Only the distinct neighbour acts: attractive along +x.
        assert!((f - Vec3::new(0.6 * 5f64.tanh(), 0.0, 0.0)).norm() < 1e-15);
        let u = separation_potential(q, &[q], 0.6, 5.0);
        assert!((u - 0.5 * 0.6 * ln_cosh(-5.0)).abs() < 1e-15);
        // At the goal centre.
        let g = goal_force(q, q, 10.0, 0.5, 1.0);
        assert_eq!(g, Vec3::zeros());
    }

    #[test]
    fn goal_force_is_minus_the_gradient_of_the_goal_potential() {
        let mut rng = Pcg64::seed_from_u64(13);
        for _ in 0..2000 {
            let qg = random_point(&mut rng, 50.0);
            let qi = qg + random_point(&mut rng, 40.0);
            if (qi - qg).norm() < 0.1 {
                continue;
            }
            let r_g = rng.random_range(0.5..20.0);
            let k_g = rng.random_range(0.05..3.0);
            let gamma = rng.random_range(0.1..3.0);
            let f = goal_force(qi, qg, r_g, k_g, gamma);
            let g = gradient(|x| goal_potential(x, qg, r_g, k_g, gamma), qi, 1e-6);
            assert!((f + g).norm() < 1e-6, "f={f:?} ∇U={g:?}");
            assert!(f.norm() <= k_g * (1.0 + 1e-12));
            assert!(goal_potential(qi, qg, r_g, k_g, gamma) > 0.0);
            // Towards the goal.
            assert!(f.dot(&(qg - qi)) >= 0.0);
        }
        // Deep inside the region the potential and force vanish.
        let qg = Vec3::new(50.0, 50.0, 80.0);
        let deep = qg + Vec3::new(0.0, 0.0, 0.5);
        assert!(goal_potential(deep, qg, 40.0, 0.5, 1.0) < 1e-30);
        assert!(goal_force(deep, qg, 40.0, 0.5, 1.0).norm() < 1e-30);
    }

    #[test]
    fn obstacle_force_is_stronger_closer_and_bounded() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        let mut previous = f64::INFINITY;
        for k in 0..=55 {
            let d = 0.1 * k as f64;
            let f = obstacle_force(d, 5.5, 1.0, 1.0, n);
            assert!(f.norm() <= 1.0 && f.norm() <= previous);
            assert!((f.normalize() - n).norm() < 1e-12);
            previous = f.norm();
        }
        // Half strength at the edge of the critical region.
        assert!((obstacle_force(5.5, 5.5, 1.0, 1.0, n).norm() - 0.5).abs() < 1e-15);
    }
}
