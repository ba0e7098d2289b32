//! The null-space-based priority of thesis eqs. `equ:ch8:nsbEq`, `equ:ch8:nsbN1`,
//! `equ:ch8:nsbN2`, `equ:ch8:nsbEqFinal` and `equ:ch8:xiBound`:
//!
//! ```text
//! f̃ = f1 + N1 f2 + N2 f3 = f + ξ,      f = f1 + f2 + f3
//! ```
//!
//! with the tasks ordered by importance (eq. `equ:ch8:ordered_seq`:
//! `{f1, f2, f3} = {f_OA, f_α, f_G}`; the law passes `f1 = 0` outside the obstacle's
//! critical region). `N1 = I − f̄1 f̄1ᵀ` projects onto the null space of `f1`, and `N2`
//! must project onto the null space of both `f1` and `f2` (the thesis's stated
//! meaning, and what the proof of Proposition `prop:ch8:convergence` uses: `N2 f3` ⟂
//! `N1 f2`).
//!
//! # Deviation 1: eq. `equ:ch8:nsbN2` as printed is not that projector
//!
//! The printed `N2 = N1 (I − f̄2 f̄2ᵀ)` removes the `f̄2` component first and the `f̄1`
//! component after; when `f1` and `f2` are not orthogonal the second step re-introduces
//! an `f̄2` component, so `N2 f3` is not ⟂ `f2` (nor ⟂ `N1 f2`), and the printed
//! `‖ξ‖ ≤ ‖f2‖ + ‖f3‖` fails (the test `printed_n2_is_not_a_null_space_projector`
//! finds both: the printed bound's operator `f̄1f̄1ᵀ + f̄2f̄2ᵀ − f̄1f̄1ᵀf̄2f̄2ᵀ` has norm up
//! to `2/√3` ≈ 1.155, reached when `f1` and `f2` are 54.7° apart, so `‖ξ‖` can exceed
//! `‖f2‖ + ‖f3‖` by 15.5 %). Here `f̄2` is replaced by the unit of
//! the part of `f2` that survived the first projection, `ĝ = N1 f2/‖N1 f2‖`:
//!
//! ```text
//! N2 = N1 (I − ĝ ĝᵀ) = I − f̄1 f̄1ᵀ − ĝ ĝᵀ        (ĝ ⟂ f̄1)
//! ξ  = −f̄1 f̄1ᵀ f2 − (f̄1 f̄1ᵀ + ĝ ĝᵀ) f3
//! ```
//!
//! `f̄1 f̄1ᵀ + ĝ ĝᵀ` is the orthogonal projector onto `span{f1, f2}`, so `N2 f3` ⟂ `f1`,
//! `f2`, and `‖ξ‖ ≤ ‖f2‖ + ‖f3‖` holds exactly. It agrees with the printed form
//! whenever `f1 ⟂ f2` (then `ĝ = f̄2`) or `f1 = 0`.
//!
//! # Deviation 2 (optional, on by default in the law): damped projectors
//!
//! `f̄ = f/‖f‖` is a unit vector however small `f` is, so `N = I − f̄ f̄ᵀ` does **not**
//! tend to `I` as `f → 0` (the proof of Proposition `prop:ch8:convergence` assumes it
//! does) and `f̃` is discontinuous wherever a task vanishes — in particular on the
//! α-lattice itself (`f_α = 0`), where the direction of a vanishing `f_α` decides which
//! component of the goal force is removed. In closed loop this makes `Θ_f` chatter,
//! `V` rise, and the flock stall short of the goal (test
//! `closed_loop_tests::exact_projectors_stall_the_flock`). With a damping `λ ≥ 0`
//! (`nsb_damping`, the damped-least-squares regularisation of null-space methods) each
//! projection is weighted by `w(s) = s²/(s² + λ²)` of its task's size `s`:
//!
//! ```text
//! N1 = I − w1 f̄1 f̄1ᵀ,   N2 = N1 (I − w2 ĝ ĝᵀ) = I − w1 f̄1 f̄1ᵀ − w2 ĝ ĝᵀ
//! w1 = w(‖f1‖),  w2 = w(‖f2 − f̄1 f̄1ᵀ f2‖)
//! ξ  = −w1 f̄1 f̄1ᵀ f2 − (w1 f̄1 f̄1ᵀ + w2 ĝ ĝᵀ) f3
//! ```
//!
//! so `N → I` as a task vanishes and `f̃` is continuous in `f2` (and in `f1` away from
//! `f1 = 0`, which the law never approaches: `f_OA` is either 0 or ≥ `k_O/2`). A task
//! much larger than `λ` keeps full priority (`1 − w = λ²/(s² + λ²)`), `‖ξ‖ ≤ ‖f2‖ + ‖f3‖`
//! still holds exactly (the weighted sum is a positive semi-definite contraction), and
//! `λ = 0` gives exactly deviation 1.
//!
//! A task of norm below [`DEGENERATE_NORM`] has `f̄ = 0` (its projector is the identity);
//! likewise `ĝ = 0` when `f2` is (numerically) parallel to `f1`. Vectors are `Vec3`; for
//! `m = 2` the z components are 0 and, with `λ = 0`, whenever `f1` and `f2` are
//! independent, `N2 = 0` (the remark after eq. `equ:ch8:ordered_seq`). Non-finite
//! inputs give non-finite outputs (the law checks its inputs); nothing here panics.

use aviary_interfaces::math::Vec3;

use crate::potentials::{unit_or_zero, DEGENERATE_NORM};

/// The pieces of eq. `equ:ch8:nsbEq` for one agent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NullSpacePriority {
    /// `f̄1 = f1/‖f1‖` (0 if `f1` ≈ 0).
    pub f1_unit: Vec3,
    /// `ĝ`: the unit of `f2`'s part ⟂ `f1` (0 if that part is ≈ 0), the direction of
    /// `f2` that `f3` must also yield to.
    pub g_unit: Vec3,
    /// The damping weights `[w1, w2]` (1 or 0 when `λ = 0`).
    pub weights: [f64; 2],
    /// `N1 f2` (⟂ `f1` when `λ = 0`).
    pub n1_f2: Vec3,
    /// `N2 f3` (⟂ `f1` and `f2` when `λ = 0`).
    pub n2_f3: Vec3,
    /// `f̃ = f1 + N1 f2 + N2 f3` (eq. `equ:ch8:nsbEq`).
    pub field: Vec3,
    /// `ξ` (eq. `equ:ch8:xiBound`, corrected and weighted), so that
    /// `f̃ = f1 + f2 + f3 + ξ` (eq. `equ:ch8:nsbEqFinal`) up to rounding.
    pub xi: Vec3,
}

/// `v` without its component along the unit (or zero) `n`.
fn reject(v: Vec3, n: Vec3) -> Vec3 {
    v - n * n.dot(&v)
}

/// `w(s) = s²/(s² + λ²)`; with `λ = 0`, 1 for `s > DEGENERATE_NORM` and 0 below.
fn weight(s: f64, damping: f64) -> f64 {
    if s <= DEGENERATE_NORM {
        0.0
    } else if damping > 0.0 {
        // s/λ may overflow for absurd inputs: then w = 1.
        let r = damping / s;
        1.0 / (1.0 + r * r)
    } else {
        1.0
    }
}

/// Eq. `equ:ch8:nsbEq` with the corrected `N2` and damping `damping` = `λ` ≥ 0 (module
/// doc) for tasks `f1` (highest priority), `f2`, `f3`. A negative or NaN `damping`
/// counts as 0.
pub fn null_space_priority(f1: Vec3, f2: Vec3, f3: Vec3, damping: f64) -> NullSpacePriority {
    let damping = if damping > 0.0 { damping } else { 0.0 };
    let f1_unit = unit_or_zero(f1);
    // Two Gram–Schmidt passes keep ĝ ⟂ f̄1 to rounding even when f2 is nearly
    // parallel to f1 (the rejection is then the difference of close numbers).
    let g = reject(reject(f2, f1_unit), f1_unit);
    let g_unit = if g.norm() > DEGENERATE_NORM {
        unit_or_zero(reject(unit_or_zero(g), f1_unit))
    } else {
        Vec3::zeros()
    };
    let w1 = weight(f1.norm(), damping);
    let w2 = weight(g.norm(), damping);
    let along1 = |v: Vec3| f1_unit * (w1 * f1_unit.dot(&v));
    let n1_f2 = f2 - along1(f2);
    let n2_f3 = if damping > 0.0 {
        f3 - along1(f3) - g_unit * (w2 * g_unit.dot(&f3))
    } else {
        // Exact projection (w ∈ {0, 1}, 0 exactly when the unit is 0): reject in turn,
        // and once more along f̄1 for rounding.
        reject(reject(reject(f3, f1_unit), g_unit), f1_unit)
    };
    let field = f1 + n1_f2 + n2_f3;
    let xi = -along1(f2) - along1(f3) - g_unit * (w2 * g_unit.dot(&f3));
    NullSpacePriority {
        f1_unit,
        g_unit,
        weights: [w1, w2],
        n1_f2,
        n2_f3,
        field,
        xi,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::math::Mat3;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn random_vec(rng: &mut Pcg64, planar: bool) -> Vec3 {
        let scale = 10f64.powf(rng.random_range(-3.0..1.0));
        let z = if planar {
            0.0
        } else {
            rng.random_range(-1.0..1.0)
        };
        Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), z) * scale
    }

    /// Random task triples, a third of them degenerate: zero tasks, (near-)parallel
    /// and anti-parallel pairs, tiny tasks.
    fn random_triple(rng: &mut Pcg64, planar: bool) -> [Vec3; 3] {
        let mut f = [0; 3].map(|_| random_vec(rng, planar));
        match rng.random_range(0..12) {
            0 => f[0] = Vec3::zeros(),
            1 => f[1] = Vec3::zeros(),
            2 => f[2] = Vec3::zeros(),
            3 => f[1] = f[0] * rng.random_range(-3.0..3.0),
            4 => f[1] = f[0] * 2.0 + random_vec(rng, planar) * 1e-9,
            5 => f[2] = f[1] * rng.random_range(-3.0..3.0),
            6 => f[2] = f[0] * 0.5 + f[1] * 0.25,
            7 => f[0] = random_vec(rng, planar) * 1e-13,
            _ => {}
        }
        f
    }

    fn check_properties(f: [Vec3; 3]) -> NullSpacePriority {
        let [f1, f2, f3] = f;
        let p = null_space_priority(f1, f2, f3, 0.0);
        let s = f1.norm() + f2.norm() + f3.norm() + 1.0;
        let tol = 1e-12 * s;
        // N1 f2 ⟂ f1; N2 f3 ⟂ f1 and ⟂ f2 (relative to the magnitudes involved).
        // (A task below DEGENERATE_NORM counts as 0: what is left of it is that small.)
        let f1_left = f1.norm().min(DEGENERATE_NORM * 1.01) * (f2.norm() + f3.norm());
        assert!(p.n1_f2.dot(&f1).abs() <= tol * f1.norm() + f1_left, "{f:?}");
        assert!(p.n2_f3.dot(&f1).abs() <= tol * f1.norm() + f1_left, "{f:?}");
        // (Likewise an N1 f2 below DEGENERATE_NORM has no direction to be ⟂ to.)
        let f2_left = 1.01 * DEGENERATE_NORM * f3.norm();
        assert!(
            p.n2_f3.dot(&f2).abs() <= 1e-9 * s * f2.norm() + f2_left,
            "{f:?} {p:?}"
        );
        assert!(
            p.n2_f3.dot(&p.n1_f2).abs() <= 1e-9 * s * p.n1_f2.norm() + f2_left,
            "{f:?}"
        );
        // ‖ξ‖ ≤ ‖f2‖ + ‖f3‖ (eq. equ:ch8:xiBound).
        assert!(p.xi.norm() <= (f2.norm() + f3.norm()) * (1.0 + 1e-12) + 1e-15);
        // f̃ = f + ξ (eq. equ:ch8:nsbEqFinal).
        assert!((p.field - (f1 + f2 + f3 + p.xi)).norm() <= tol);
        // Projections never lengthen a task.
        assert!(p.n1_f2.norm() <= f2.norm() * (1.0 + 1e-12) + 1e-15);
        assert!(p.n2_f3.norm() <= f3.norm() * (1.0 + 1e-12) + 1e-15);
        p
    }

    #[test]
    fn projections_are_orthogonal_and_xi_is_bounded_3d() {
        let mut rng = Pcg64::seed_from_u64(40);
        for _ in 0..20000 {
            check_properties(random_triple(&mut rng, false));
        }
    }

    #[test]
    fn in_the_plane_two_independent_tasks_leave_no_room_for_the_third() {
        let mut rng = Pcg64::seed_from_u64(41);
        for _ in 0..20000 {
            let f = random_triple(&mut rng, true);
            let p = check_properties(f);
            assert_eq!(p.field.z, 0.0);
            let [f1, f2, f3] = f;
            let independent =
                f1.cross(&f2).norm() > 1e-6 * f1.norm() * f2.norm() && f1.norm() > DEGENERATE_NORM;
            if independent {
                assert!(p.n2_f3.norm() <= 1e-9 * f3.norm(), "{f:?} {p:?}");
            }
        }
    }

    #[test]
    fn zero_tasks_have_identity_projectors() {
        let f2 = Vec3::new(1.0, 2.0, 3.0);
        let f3 = Vec3::new(-0.5, 0.1, 0.2);
        let p = null_space_priority(Vec3::zeros(), f2, f3, 0.0);
        assert_eq!(p.n1_f2, f2);
        // f1 = 0: N2 = I − f̄2 f̄2ᵀ, the printed form.
        let f2u = f2.normalize();
        assert!((p.n2_f3 - (f3 - f2u * f2u.dot(&f3))).norm() < 1e-15);
        let p = null_space_priority(Vec3::zeros(), Vec3::zeros(), f3, 0.0);
        assert_eq!((p.field, p.xi), (f3, Vec3::zeros()));
        let p = null_space_priority(Vec3::new(1e-13, 0.0, 0.0), f2, f3, 0.0);
        assert_eq!(p.f1_unit, Vec3::zeros());
    }

    #[test]
    fn the_top_task_is_never_cancelled() {
        // f̃ = 0 only if every task is 0 (Proposition prop:ch8:convergence): f̃'s
        // component along f1 is exactly ‖f1‖.
        let mut rng = Pcg64::seed_from_u64(42);
        for _ in 0..5000 {
            let f = random_triple(&mut rng, false);
            let p = null_space_priority(f[0], f[1], f[2], 0.0);
            let along = p.field.dot(&p.f1_unit);
            assert!(
                (along - f[0].norm() * p.f1_unit.norm()).abs()
                    <= 1e-12 * (1.0 + f[0].norm() + f[1].norm() + f[2].norm())
            );
        }
        // The thesis's local minimum f1 + f2 + f3 = 0 with nonzero tasks is escaped.
        let f1 = Vec3::new(1.0, 0.0, 0.0);
        let f2 = Vec3::new(-0.5, 1.0, 0.0);
        let f3 = -(f1 + f2);
        let p = null_space_priority(f1, f2, f3, 0.0);
        assert!(p.field.norm() > 0.5);
    }

    /// The printed eq. `equ:ch8:nsbN2`, `N2 = N1 (I − f̄2 f̄2ᵀ)`, and its ξ (eq.
    /// `equ:ch8:xiBound`): `N2 f3` is not ⟂ `f2` and `‖ξ‖ ≤ ‖f2‖ + ‖f3‖` fails, which is
    /// why the module uses `ĝ` instead of `f̄2`.
    #[test]
    fn printed_n2_is_not_a_null_space_projector() {
        let outer = |u: Vec3| u * u.transpose();
        let printed = |f1: Vec3, f2: Vec3| -> (Mat3, Mat3) {
            let (a, b) = (f1.normalize(), f2.normalize());
            let n1 = Mat3::identity() - outer(a);
            let n2 = n1 * (Mat3::identity() - outer(b));
            let xi3 = outer(a) + outer(b) - outer(a) * outer(b);
            (n2, xi3)
        };
        // A concrete case: f1, f2 at 45°, f3 along f2.
        let f1 = Vec3::new(1.0, 0.0, 0.0);
        let f2 = Vec3::new(1.0, 1.0, 0.0);
        let f3 = Vec3::new(0.0, 1.0, 0.3);
        let (n2, _) = printed(f1, f2);
        let n2_f3 = n2 * f3;
        assert!(
            n2_f3.dot(&f2).abs() > 0.1,
            "printed N2 f3 · f2 = {}",
            n2_f3.dot(&f2)
        );
        let ours = null_space_priority(f1, f2, f3, 0.0);
        assert!(ours.n2_f3.dot(&f2).abs() < 1e-15);
        // The printed ξ bound is violated; search the worst ratio over random triples.
        let mut rng = Pcg64::seed_from_u64(43);
        let mut worst: f64 = 0.0;
        for _ in 0..20000 {
            let [f1, f2, f3] = [0; 3].map(|_| random_vec(&mut rng, false));
            let (_, xi3) = printed(f1, f2);
            let a = f1.normalize();
            let xi = -(a * a.dot(&f2)) - xi3 * f3;
            worst = worst.max(xi.norm() / (f2.norm() + f3.norm()));
            let ours = null_space_priority(f1, f2, f3, 0.0);
            assert!(ours.xi.norm() <= (f2.norm() + f3.norm()) * (1.0 + 1e-12));
        }
        // The supremum is the operator's largest norm, 2/√3 (f1, f2 at 54.7°).
        assert!(worst > 1.1, "printed ‖ξ‖/(‖f2‖+‖f3‖) reached only {worst}");
        assert!(worst <= 2.0 / 3f64.sqrt() + 1e-9, "{worst}");
        let magic = 1f64 / 3f64.sqrt();
        let (f1, f2) = (
            Vec3::x(),
            Vec3::new(magic, (1.0 - magic * magic).sqrt(), 0.0),
        );
        let (_, xi3) = printed(f1, f2);
        let norm = xi3.svd(false, false).singular_values.max();
        assert!((norm - 2.0 / 3f64.sqrt()).abs() < 1e-9, "{norm}");
    }

    /// With damping λ > 0: ξ's bound and f̃ = f + ξ still hold exactly; what is left of
    /// a task's component along a higher one is at most `λ²/(s² + λ²)` of it; and `λ = 0`
    /// is the exact projector.
    #[test]
    fn damped_projectors_keep_the_bound_and_fade_with_the_task() {
        let mut rng = Pcg64::seed_from_u64(44);
        for _ in 0..20000 {
            let planar = rng.random_bool(0.3);
            let f = random_triple(&mut rng, planar);
            let [f1, f2, f3] = f;
            let lambda = 10f64.powf(rng.random_range(-3.0..0.0));
            let p = null_space_priority(f1, f2, f3, lambda);
            let s = f1.norm() + f2.norm() + f3.norm() + 1.0;
            assert!(p.xi.norm() <= (f2.norm() + f3.norm()) * (1.0 + 1e-12) + 1e-15);
            assert!((p.field - (f1 + f2 + f3 + p.xi)).norm() <= 1e-12 * s);
            assert!(p.n1_f2.norm() <= f2.norm() * (1.0 + 1e-12) + 1e-15);
            assert!(p.n2_f3.norm() <= f3.norm() * (1.0 + 1e-12) + 1e-15);
            let s1 = f1.norm();
            let left1 = lambda * lambda / (s1 * s1 + lambda * lambda);
            assert!(p.n1_f2.dot(&p.f1_unit).abs() <= left1 * f2.norm() + 1e-12 * s);
            assert!(p.weights.iter().all(|w| (0.0..=1.0).contains(w)));
            // λ → 0 recovers the exact projector.
            let exact = null_space_priority(f1, f2, f3, 0.0);
            let tiny = null_space_priority(f1, f2, f3, 1e-9);
            let floor = 1e-12 * s + 1e-6 * (f2.norm() + f3.norm());
            if s1 > 1e-3
                && p.g_unit.norm() > 0.0
                && (f2 - p.f1_unit * p.f1_unit.dot(&f2)).norm() > 1e-3
            {
                assert!((exact.field - tiny.field).norm() <= floor, "{f:?}");
            }
        }
    }

    /// The damped field is continuous where a task vanishes; the exact one jumps by the
    /// vanishing task's direction (what makes `Θ_f` chatter on the α-lattice).
    #[test]
    fn damped_field_is_continuous_where_a_task_vanishes() {
        let mut rng = Pcg64::seed_from_u64(45);
        let mut exact_jump: f64 = 0.0;
        for _ in 0..5000 {
            let f3 = random_vec(&mut rng, false);
            let f1 = if rng.random_bool(0.5) {
                Vec3::zeros()
            } else {
                random_vec(&mut rng, false)
            };
            let u = random_vec(&mut rng, false).normalize();
            let lambda = 0.1;
            let at_zero = null_space_priority(f1, Vec3::zeros(), f3, lambda).field;
            for delta in [1e-3, 1e-5, 1e-8] {
                let near = null_space_priority(f1, u * delta, f3, lambda).field;
                // ‖Δf̃‖ ≤ δ + w(δ) ‖f3‖ ≤ δ + (δ/λ)² ‖f3‖.
                let bound = delta + (delta / lambda).powi(2) * f3.norm();
                assert!((near - at_zero).norm() <= bound * (1.0 + 1e-9) + 1e-14);
                let exact_near = null_space_priority(f1, u * delta, f3, 0.0).field;
                let exact_zero = null_space_priority(f1, Vec3::zeros(), f3, 0.0).field;
                exact_jump =
                    exact_jump.max((exact_near - exact_zero).norm() / (f3.norm() + 1e-300));
            }
        }
        // Without damping an infinitesimal f2 removes a finite part of f3.
        assert!(exact_jump > 0.9, "{exact_jump}");
    }
}
