//! The solid ellipsoid of thesis chapter 4 (§ "Determining Tᵢ for ellipsoidal obstacles").
//!
//! In the ellipsoid's own frame the surface is eq. `equ:ch4:ellipsoid`,
//!
//! ```text
//! h₁(σ) = x²/a² + y²/b² + z²/c² − 1 = 0,
//! ```
//!
//! where the thesis calls 2a, 2b, 2c the lengths of the principal axes: `a`, `b`, `c`
//! here ([`Ellipsoid::semi_axes`]) are the SEMI-axis lengths. A world point `p` has
//! local coordinates `Rᵀ(p − center)` with `R` = [`Ellipsoid::rotation`] (body → world).
//!
//! Every query is closed form except [`Ellipsoid::nearest_point`], which bisects a
//! monotone function to full f64 precision (Eberly 2013, see `ellipsoid_nearest.rs`).

use crate::math::{Rot3, Vec3};

use super::ellipsoid_nearest::nearest_on_axis_aligned;

/// Largest tolerated deviation of `RᵀR` from the identity (entry-wise) for
/// [`Ellipsoid::new`]: a rotation built by nalgebra is orthonormal to ~1e-15.
const ORTHONORMAL_TOL: f64 = 1e-9;

/// A solid ellipsoid: { x : ‖diag(1/a,1/b,1/c) Rᵀ(x − center)‖ ≤ 1 } (thesis eq.
/// `equ:ch4:ellipsoid`; a, b, c are SEMI-axis lengths: the thesis's 2a, 2b, 2c are the
/// principal axes).
///
/// Build it with [`Ellipsoid::new`] or [`Ellipsoid::axis_aligned`], which check the
/// fields; the fields are public for reading (a hand-built value with a zero axis or a
/// non-orthonormal rotation gives meaningless answers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Centre [m], world.
    pub center: Vec3,
    /// Semi-axis lengths (a, b, c) along the body x, y, z axes [m], each > 0.
    pub semi_axes: Vec3,
    /// Orientation, body → world (columns: the body axes in the world frame).
    pub rotation: Rot3,
}

/// Why [`Ellipsoid::new`] (or [`Ellipsoid::axis_aligned`]) refused its arguments.
/// `field` names the offending field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EllipsoidError {
    /// A component is NaN or infinite.
    #[error("{field} must be finite, got {value}")]
    NotFinite {
        /// The offending field, e.g. `center.y` or `rotation`.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// A semi-axis is not strictly positive.
    #[error("{field} must be > 0 [m], got {value}")]
    NotPositive {
        /// The offending field, e.g. `semi_axes.z`.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// `rotation` is not a proper rotation (RᵀR ≠ I or det R ≠ 1 beyond 1e-9).
    #[error("rotation is not orthonormal with determinant 1 (deviation {deviation})")]
    NotRotation {
        /// Largest entry-wise deviation of RᵀR from I, or |det R − 1| if larger.
        deviation: f64,
    },
}

impl Ellipsoid {
    /// Checks and builds an ellipsoid: finite centre, finite semi-axes > 0 [m], finite
    /// proper rotation (body → world).
    pub fn new(center: Vec3, semi_axes: Vec3, rotation: Rot3) -> Result<Self, EllipsoidError> {
        for (value, field) in center.iter().zip(["center.x", "center.y", "center.z"]) {
            if !value.is_finite() {
                return Err(EllipsoidError::NotFinite {
                    field,
                    value: *value,
                });
            }
        }
        for (value, field) in semi_axes
            .iter()
            .zip(["semi_axes.x", "semi_axes.y", "semi_axes.z"])
        {
            if !value.is_finite() {
                return Err(EllipsoidError::NotFinite {
                    field,
                    value: *value,
                });
            }
            if *value <= 0.0 {
                return Err(EllipsoidError::NotPositive {
                    field,
                    value: *value,
                });
            }
        }
        let m = rotation.matrix();
        if let Some(value) = m.iter().find(|v| !v.is_finite()) {
            return Err(EllipsoidError::NotFinite {
                field: "rotation",
                value: *value,
            });
        }
        let orthogonality = (m.transpose() * m - crate::math::Mat3::identity()).amax();
        let deviation = orthogonality.max((m.determinant() - 1.0).abs());
        if deviation > ORTHONORMAL_TOL {
            return Err(EllipsoidError::NotRotation { deviation });
        }
        Ok(Self {
            center,
            semi_axes,
            rotation,
        })
    }

    /// An ellipsoid whose axes are the world axes (see [`Ellipsoid::new`]).
    pub fn axis_aligned(center: Vec3, semi_axes: Vec3) -> Result<Self, EllipsoidError> {
        Self::new(center, semi_axes, Rot3::identity())
    }

    /// World point [m] → local coordinates `Rᵀ(p − center)` [m].
    pub fn to_local(&self, p: &Vec3) -> Vec3 {
        self.rotation.inverse_transform_vector(&(p - self.center))
    }

    /// Local coordinates [m] → world point `R q + center` [m].
    pub fn to_world(&self, q: &Vec3) -> Vec3 {
        self.rotation * q + self.center
    }

    /// h₁ of eq. `equ:ch4:ellipsoid` at a world point: x²/a² + y²/b² + z²/c² − 1 in
    /// local coordinates (dimensionless; < 0 inside, 0 on the surface, > 0 outside).
    pub fn implicit(&self, p: &Vec3) -> f64 {
        self.to_local(p)
            .component_div(&self.semi_axes)
            .norm_squared()
            - 1.0
    }

    /// ∇h₁ at a world point [1/m], world frame (outward normal direction on the
    /// surface; zero at the centre).
    pub fn gradient(&self, p: &Vec3) -> Vec3 {
        let q = self.to_local(p);
        let s2 = self.semi_axes.component_mul(&self.semi_axes);
        self.rotation * (2.0 * q).component_div(&s2)
    }

    /// True strictly inside (h₁ < 0).
    pub fn contains(&self, p: &Vec3) -> bool {
        self.implicit(p) < 0.0
    }

    /// Where the line `origin + t·dir` crosses the surface: `(t_entry, t_exit)` with
    /// `t_entry ≤ t_exit`, in units of `dir` (any non-zero length; `t` may be
    /// negative, i.e. behind the origin, and `t_entry < 0 < t_exit` when the origin
    /// is inside). `None` when the line misses (or `dir` is zero); a tangent line
    /// gives `t_entry == t_exit`.
    ///
    /// Closed form: the quadratic |o + t d|² = 1 in the coordinates scaled to the unit
    /// sphere, with the discriminant taken from the line's closest approach to the
    /// centre and the cancellation-free root pair, after E. Haines, J. Günther,
    /// T. Akenine-Möller, "Precision Improvements for Ray/Sphere Intersection", Ray
    /// Tracing Gems, 2019.
    pub fn ray_interval(&self, origin: &Vec3, dir: &Vec3) -> Option<(f64, f64)> {
        let o = self.to_local(origin).component_div(&self.semi_axes);
        let d = self
            .rotation
            .inverse_transform_vector(dir)
            .component_div(&self.semi_axes);
        let a = d.norm_squared();
        if !(a > 0.0 && a.is_finite()) {
            return None;
        }
        let b = o.dot(&d);
        let foot = o - d * (b / a);
        let h = 1.0 - foot.norm_squared();
        if h.is_nan() || h < 0.0 {
            return None;
        }
        let c = o.norm_squared() - 1.0;
        let q = -(b + (a * h).sqrt().copysign(b));
        if q == 0.0 {
            // b = 0 and h = 0: the origin is on the surface, the line tangent there.
            return Some((0.0, 0.0));
        }
        let (t0, t1) = (q / a, c / q);
        Some((t0.min(t1), t0.max(t1)))
    }

    /// The exact closest point of the surface to `p` [m], world. Robust for `p`
    /// outside, inside, on the surface, on a principal axis or plane, at the centre and
    /// for equal semi-axes (at the centre of a sphere any surface point is closest:
    /// the one on the longest body axis is returned).
    ///
    /// Method: D. Eberly, "Distance from a Point to an Ellipse, an Ellipsoid, or a
    /// Hyperellipsoid", Geometric Tools, 2013 (reduction to the first octant with
    /// sorted axes, bisection of the monotone root function, closed-form degenerate
    /// cases).
    pub fn nearest_point(&self, p: &Vec3) -> Vec3 {
        self.to_world(&nearest_on_axis_aligned(&self.semi_axes, &self.to_local(p)))
    }

    /// Euclidean signed distance to the surface [m]: > 0 outside, < 0 inside
    /// (consistent with [`Ellipsoid::contains`]), 0 on the surface.
    pub fn signed_distance(&self, p: &Vec3) -> f64 {
        self.project(p).0
    }

    /// [`Ellipsoid::signed_distance`] [m] and [`Ellipsoid::nearest_point`] [m], world,
    /// from one nearest-point solve (the distance is measured in the local frame, free
    /// of the rotation's rounding).
    pub fn project(&self, p: &Vec3) -> (f64, Vec3) {
        let q = self.to_local(p);
        let x = nearest_on_axis_aligned(&self.semi_axes, &q);
        let d = (q - x).norm();
        let inside = q.component_div(&self.semi_axes).norm_squared() < 1.0;
        (if inside { -d } else { d }, self.to_world(&x))
    }

    /// Exact half extents of the world-axis-aligned bounding box [m] (centred on
    /// [`Ellipsoid::center`]): `sqrt(Σ_j (R_ij s_j)²)` for world axis i.
    pub fn aabb_half_extents(&self) -> Vec3 {
        let m = self.rotation.matrix();
        Vec3::from_fn(|i, _| {
            (0..3)
                .map(|j| (m[(i, j)] * self.semi_axes[j]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
    }

    /// Radius of the smallest centred ball holding the ellipsoid: the largest
    /// semi-axis [m].
    pub fn bounding_radius(&self) -> f64 {
        self.semi_axes.max()
    }
}
