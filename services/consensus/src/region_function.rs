//! The smooth region (sigmoid) function `Γ` of thesis eq. `equ:regionFunction` and its
//! antiderivative, from which the goal potential `U_{i,G}` is built.
//!
//! `Γ(z) = 0.5 + 0.5 tanh(γ z)` is ≈ 0 deep inside a region of interest (`z ≪ 0`) and
//! ≈ 1 far outside it (`z ≫ 0`); `z` is a signed distance to the region's boundary
//! (`z = ‖q_i − q_G‖ − R_G` for the goal, `z = C − ‖q_i − q*‖` for an obstacle's
//! critical region).
//!
//! The thesis gives the goal force `f_{i,G} = k_G Γ_G n_iG` (eq. `equ:ch8:goal_gradient`)
//! but not `U_{i,G}` itself. Since `Γ(z) = σ(2γz)` (the logistic function), its
//! antiderivative is a softplus:
//!
//! ```text
//! ∫ Γ(z) dz = (1/(2γ)) ln(1 + exp(2γz))       (→ 0 as z → −∞, ≈ z as z → +∞)
//! ```
//!
//! so `U_{i,G} = k_G (1/(2γ)) ln(1 + exp(2γ z_G))` has `−∇U_{i,G} = f_{i,G}` exactly and
//! vanishes deep inside the goal region (its global minimum, as the thesis asks).

/// `Γ(z) = 0.5 + 0.5 tanh(γ z)` (eq. `equ:regionFunction`), in `[0, 1]`.
///
/// `gamma` is the slope `γ` [1/m]; `z` a signed distance [m]. Stable for every finite
/// input (`tanh` saturates); a NaN input gives NaN (callers check their inputs).
pub fn region(z: f64, gamma: f64) -> f64 {
    0.5 + 0.5 * (gamma * z).tanh()
}

/// The antiderivative of [`region`] that vanishes at `z → −∞`:
/// `(1/(2γ)) ln(1 + exp(2γz))` [m], so `d/dz region_integral(z, γ) = region(z, γ)`.
///
/// Computed as the stable softplus `max(x, 0) + ln(1 + exp(−|x|))` with `x = 2γz`:
/// no overflow for large `z`, no loss of the tail for very negative `z`. `gamma` must be
/// > 0 (validated by the parameters); a NaN input gives NaN.
pub fn region_integral(z: f64, gamma: f64) -> f64 {
    let x = 2.0 * gamma * z;
    let softplus = x.max(0.0) + (-x.abs()).exp().ln_1p();
    softplus / (2.0 * gamma)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    #[test]
    fn derivative_of_the_integral_is_the_region_function() {
        let mut rng = Pcg64::seed_from_u64(1);
        for _ in 0..5000 {
            let gamma = rng.random_range(0.05..5.0);
            let z = rng.random_range(-30.0..30.0);
            let h = 1e-5;
            let fd = (region_integral(z + h, gamma) - region_integral(z - h, gamma)) / (2.0 * h);
            let g = region(z, gamma);
            // Central difference error ~ h² Γ''' (bounded by ~γ²) plus rounding of
            // the integral's value (|∫| ≤ |z| + 1/γ) over 2h.
            let tol = 1e-8 * (1.0 + gamma * gamma) + 1e-10 * (z.abs() + 1.0 / gamma) / h;
            assert!((fd - g).abs() < tol, "γ={gamma} z={z}: fd={fd} Γ={g}");
        }
    }

    #[test]
    fn limits_and_range() {
        for gamma in [0.1, 1.0, 10.0] {
            // Deep inside: both vanish; the integral's tail stays positive.
            assert!(region(-1e3, gamma) < 1e-12);
            let inside = region_integral(-1e3, gamma);
            assert!((0.0..1e-12).contains(&inside));
            // Far outside: Γ → 1, the integral grows like z (no overflow).
            assert!((region(1e3, gamma) - 1.0).abs() < 1e-12);
            let far = region_integral(1e6, gamma);
            assert!((far - 1e6).abs() < 1e-6 * 1e6, "{far}");
            // On the boundary: Γ = 1/2, integral = ln 2/(2γ).
            assert!((region(0.0, gamma) - 0.5).abs() < 1e-15);
            let b = region_integral(0.0, gamma);
            assert!((b - std::f64::consts::LN_2 / (2.0 * gamma)).abs() < 1e-15);
        }
        // Extreme arguments never overflow or produce NaN.
        for z in [f64::MAX, -f64::MAX, 1e308, -1e308] {
            assert!(region(z, 1.0).is_finite());
            let v = region_integral(z, 1.0);
            assert!(!v.is_nan());
        }
        let mut rng = Pcg64::seed_from_u64(2);
        for _ in 0..1000 {
            let z = rng.random_range(-100.0..100.0);
            let g = region(z, rng.random_range(0.01..10.0));
            assert!((0.0..=1.0).contains(&g));
        }
    }

    #[test]
    fn region_is_monotone_and_the_integral_is_convex() {
        let mut rng = Pcg64::seed_from_u64(3);
        for _ in 0..2000 {
            let gamma = rng.random_range(0.05..5.0);
            let a = rng.random_range(-20.0..20.0);
            let b = a + rng.random_range(0.0..5.0);
            assert!(region(a, gamma) <= region(b, gamma));
            let mid = region_integral(0.5 * (a + b), gamma);
            let chord = 0.5 * (region_integral(a, gamma) + region_integral(b, gamma));
            assert!(mid <= chord + 1e-12);
        }
    }
}
