//! Orientation vector `r(Θ)` of the ch8 model (eq. `equ:ch8:model`, and the `m = 3`
//! form of §`sec:ch8:simulation`) and the orientation angles `Θ_f` of a vector (eq.
//! `equ:ch8:f_i_new`: `f̃ = ‖f̃‖ r(Θ_f)`).
//!
//! `Θ = [θ, ψ]`: `θ` the flight-path angle (up positive), `ψ` the heading from +x (East)
//! counter-clockwise, world ENU z up. In the plane (`m = 2`) only `ψ` is used and
//! `θ ≡ 0`.

use aviary_interfaces::math::Vec3;
use std::f64::consts::PI;

/// Dimension `m` of the workspace (thesis: `m ∈ {2, 3}`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dims {
    /// `m = 2`: motion in the horizontal plane, `Θ = [0, ψ]`, z components ignored.
    Two,
    /// `m = 3`: `Θ = [θ, ψ]`.
    Three,
}

impl Dims {
    /// The vector as the workspace sees it: z zeroed for `Two`, unchanged for `Three`.
    pub fn project(self, v: Vec3) -> Vec3 {
        match self {
            Dims::Two => Vec3::new(v.x, v.y, 0.0),
            Dims::Three => v,
        }
    }

    /// `m`.
    pub fn m(self) -> usize {
        match self {
            Dims::Two => 2,
            Dims::Three => 3,
        }
    }
}

/// Below this norm a vector has no orientation and [`field_angles`] holds the previous
/// angles.
pub const ANGLE_EPS: f64 = 1e-9;

/// Wraps an angle to `(−π, π]` [rad]. Non-finite input gives NaN.
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return f64::NAN;
    }
    if a > -PI && a <= PI {
        return a;
    }
    let mut w = a.rem_euclid(2.0 * PI); // [0, 2π)
    if w > PI {
        w -= 2.0 * PI;
    }
    // rem_euclid can round up to exactly 2π for tiny negative inputs.
    if w <= -PI {
        w += 2.0 * PI;
    }
    w
}

/// `r(Θ)`: `[cosθ cosψ, cosθ sinψ, sinθ]` for `m = 3`, `[cosψ, sinψ, 0]` for `m = 2`
/// (unit, world ENU).
pub fn direction(angles: [f64; 2], dims: Dims) -> Vec3 {
    let [theta, psi] = angles;
    match dims {
        Dims::Three => Vec3::new(
            theta.cos() * psi.cos(),
            theta.cos() * psi.sin(),
            theta.sin(),
        ),
        Dims::Two => Vec3::new(psi.cos(), psi.sin(), 0.0),
    }
}

/// `Θ_f` of `f` (eq. `equ:ch8:f_i_new`), each in `(−π, π]`: `ψ_f = atan2(f_y, f_x)`,
/// `θ_f = atan2(f_z, hypot(f_x, f_y))` (`θ_f ≡ 0` for `m = 2`, where `f_z` is ignored).
///
/// Where an angle is undefined it holds `previous` (wrapped): both when `‖f‖ ≤`
/// [`ANGLE_EPS`] or `f` is not finite, `ψ_f` alone when `f` is vertical
/// (`hypot(f_x, f_y) ≤ ANGLE_EPS ‖f‖`, where `r(θ_f = ±π/2, ψ)` is vertical for any ψ).
pub fn field_angles(f: Vec3, previous: [f64; 2], dims: Dims) -> [f64; 2] {
    let f = dims.project(f);
    let held = [wrap_angle(previous[0]), wrap_angle(previous[1])];
    let norm = f.norm();
    if !norm.is_finite() || norm <= ANGLE_EPS {
        return match dims {
            Dims::Two => [0.0, held[1]],
            Dims::Three => held,
        };
    }
    let horizontal = f.x.hypot(f.y);
    let psi = if horizontal <= ANGLE_EPS * norm {
        held[1]
    } else {
        wrap_angle(f.y.atan2(f.x))
    };
    let theta = match dims {
        Dims::Two => 0.0,
        Dims::Three => wrap_angle(f.z.atan2(horizontal)),
    };
    [theta, psi]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    #[test]
    fn wrap_is_in_range_and_preserves_the_angle() {
        let mut rng = Pcg64::seed_from_u64(30);
        for _ in 0..20000 {
            let a: f64 = rng.random_range(-1e4..1e4);
            let w = wrap_angle(a);
            assert!(w > -PI && w <= PI, "{a} → {w}");
            assert!((w.sin() - a.sin()).abs() < 1e-9 && (w.cos() - a.cos()).abs() < 1e-9);
        }
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(-1e-300), -1e-300);
        assert!(wrap_angle(f64::NAN).is_nan() && wrap_angle(f64::INFINITY).is_nan());
    }

    #[test]
    fn direction_is_unit_and_angles_invert_it() {
        let mut rng = Pcg64::seed_from_u64(31);
        for case in 0..20000 {
            let dims = if case % 3 == 0 {
                Dims::Two
            } else {
                Dims::Three
            };
            let scale = 10f64.powf(rng.random_range(-6.0..6.0));
            let f = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            ) * scale;
            let previous = [rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0)];
            let angles = field_angles(f, previous, dims);
            assert!(angles.iter().all(|a| *a > -PI && *a <= PI));
            let r = direction(angles, dims);
            assert!((r.norm() - 1.0).abs() < 1e-12);
            let fp = dims.project(f);
            if fp.norm() > ANGLE_EPS {
                assert!((r - fp.normalize()).norm() < 1e-9, "{f:?} → {angles:?}");
            }
            // Random angles: r is unit, and Θ_f(r(Θ)) = Θ (wrapped, |θ| < π/2).
            let theta = match dims {
                Dims::Two => 0.0,
                Dims::Three => rng.random_range(-1.5..1.5),
            };
            let psi = rng.random_range(-20.0..20.0);
            let r = direction([theta, psi], dims);
            assert!((r.norm() - 1.0).abs() < 1e-12);
            let back = field_angles(r, [0.0, 0.0], dims);
            assert!((back[0] - theta).abs() < 1e-9);
            assert!(wrap_angle(back[1] - psi).abs() < 1e-9);
        }
    }

    #[test]
    fn undefined_angles_hold_the_previous_value() {
        let prev = [0.3, 7.0]; // unwrapped ψ
        let held = [0.3, wrap_angle(7.0)];
        assert_eq!(field_angles(Vec3::zeros(), prev, Dims::Three), held);
        assert_eq!(
            field_angles(Vec3::new(f64::NAN, 0.0, 1.0), prev, Dims::Three),
            held
        );
        assert_eq!(field_angles(Vec3::zeros(), prev, Dims::Two), [0.0, held[1]]);
        // Vertical: θ defined, ψ held.
        let up = field_angles(Vec3::new(0.0, 0.0, 2.0), prev, Dims::Three);
        assert_eq!(up, [PI / 2.0, held[1]]);
        let down = field_angles(Vec3::new(1e-12, 0.0, -2.0), prev, Dims::Three);
        assert_eq!(down[1], held[1]);
        assert!((down[0] + PI / 2.0).abs() < 1e-9);
        // In the plane a vertical field has no direction.
        assert_eq!(
            field_angles(Vec3::new(0.0, 0.0, 2.0), prev, Dims::Two),
            [0.0, held[1]]
        );
    }
}
