//! The steering map F(w₁, w₂) of the pure-pursuit law (thesis eq. `equ:ch5:u_pp`, after
//! Wang et al. 2018).
//!
//! ```text
//! f(w₁, w₂) = w₂ − (w₁·w₂) w₁
//! F(w₁, w₂) = 0                    if f(w₁, w₂) = 0
//!           = f(w₁, w₂) / ‖f(w₁, w₂)‖  otherwise
//! ```
//!
//! For a unit `w₁`, `f` is the component of `w₂` perpendicular to `w₁`, so `F` is the unit
//! vector in span{w₁, w₂}, perpendicular to `w₁`, that turns `w₁` towards `w₂`.

use aviary_interfaces::math::Vec3;

/// Relative size below which `f(w₁, w₂)` counts as zero: `‖f‖ ≤ PARALLEL_TOLERANCE · ‖w₂‖`.
///
/// The thesis tests `f = 0` exactly; in floating point a `w₂` parallel to `w₁` leaves a
/// round-off residue of ~1e-16·‖w₂‖ whose normalisation would be a random direction.
pub const PARALLEL_TOLERANCE: f64 = 1e-9;

/// `f(w₁, w₂) = w₂ − (w₁·w₂) w₁`: the part of `w₂` perpendicular to the unit vector `w₁`.
pub fn perpendicular_component(w1: &Vec3, w2: &Vec3) -> Vec3 {
    w2 - w1 * w1.dot(w2)
}

/// `F(w₁, w₂)`: unit steering direction perpendicular to the unit vector `w₁`, pointing
/// towards `w₂`; the zero vector when `w₂` is parallel (or anti-parallel) to `w₁`, zero,
/// or not finite.
pub fn steering_map(w1: &Vec3, w2: &Vec3) -> Vec3 {
    let f = perpendicular_component(w1, w2);
    let norm = f.norm();
    if !norm.is_finite() || norm <= PARALLEL_TOLERANCE * w2.norm() || norm == 0.0 {
        Vec3::zeros()
    } else {
        f / norm
    }
}

/// Angle [rad] ∈ [0, π] between the unit vector `w₁` and `w₂`: `acos(w₁·w₂/‖w₂‖)`; 0
/// when `w₂ = 0`.
pub fn angle_between(w1: &Vec3, w2: &Vec3) -> f64 {
    let n = w2.norm();
    if n > 0.0 {
        (w1.dot(w2) / n).clamp(-1.0, 1.0).acos()
    } else {
        0.0
    }
}

/// A deterministic unit vector perpendicular to the unit vector `w`, for the degenerate
/// cases where the laws leave the turning direction undefined: the horizontal "left" of
/// `w` (`e₃ × w`), or `+y` projected ⟂ `w` when `w` is vertical.
pub fn fallback_perpendicular(w: &Vec3) -> Vec3 {
    let left = Vec3::z().cross(w);
    let n = left.norm();
    if n > 1e-6 {
        left / n
    } else {
        let y = perpendicular_component(w, &Vec3::y());
        y / y.norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perpendicular_and_towards_w2() {
        let w1 = Vec3::new(1.0, 0.0, 0.0);
        let w2 = Vec3::new(1.0, 2.0, -1.0);
        let f = steering_map(&w1, &w2);
        assert!(f.dot(&w1).abs() < 1e-15);
        assert!(f.dot(&w2) > 0.0);
        assert!((f.norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn fallback_is_unit_and_perpendicular() {
        for w in [
            Vec3::x(),
            Vec3::z(),
            -Vec3::z(),
            Vec3::new(0.3, -0.4, 0.866),
        ] {
            let w = w.normalize();
            let p = fallback_perpendicular(&w);
            assert!(p.dot(&w).abs() < 1e-12 && (p.norm() - 1.0).abs() < 1e-12);
        }
        assert!((fallback_perpendicular(&Vec3::x()) - Vec3::y()).norm() < 1e-15);
    }

    #[test]
    fn zero_when_parallel_or_degenerate() {
        let w1 = Vec3::new(0.0, 0.6, 0.8);
        assert_eq!(steering_map(&w1, &(w1 * 3.7)), Vec3::zeros());
        assert_eq!(steering_map(&w1, &(-w1 * 0.2)), Vec3::zeros());
        assert_eq!(steering_map(&w1, &Vec3::zeros()), Vec3::zeros());
        assert_eq!(
            steering_map(&w1, &Vec3::new(f64::NAN, 0.0, 0.0)),
            Vec3::zeros()
        );
    }
}
