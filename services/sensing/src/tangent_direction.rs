//! The tangent direction `T_i` of thesis ch. 4 (§ `ssec:ch4:Ti`, remark `rem:Ti`): the
//! vector from the vehicle at `P₀` to a point `P` where it touches the obstacle's
//! ellipsoid `E`, chosen to make the smallest angle with the heading `a(τ)`; with
//! `a(τ)` it spans the plane of avoidance `P_av` (eq. `equ:ch4:Pav`).
//!
//! # The problem (eq. `equ:ch4:optProblem`)
//!
//! Maximise `cos∠(P − P₀, a) = (P − P₀)·a / ‖P − P₀‖` (the thesis minimises its
//! negative, `f(σ)`) subject to `h₁(P) = 0` (`P` on `E`, eq. `equ:ch4:ellipsoid`) and
//! `h₂(P) = (P − P₀)·∇h₁(P) = 0` (the line `P₀P` is tangent to `E` at `P`).
//!
//! # Reduction to one angle
//!
//! In the ellipsoid's normalised frame `q = L(p − c)`, `L = diag(1/a, 1/b, 1/c) Rᵀ`,
//! `E` is the unit sphere and, since `∇h₁(p) = 2 Lᵀ q`, `h₂ = 2 (q − q₀)·q`. On the
//! sphere (`q·q = 1`) tangency is `q·q₀ = 1`: the touching points form the contact
//! circle of the tangent cone, centre `m = q₀/‖q₀‖²`, radius `ρ = √(1 − 1/‖q₀‖²)`, in
//! the plane ⟂ `q₀` (it exists iff `‖q₀‖ > 1`, i.e. `P₀` outside `E`). With `u, v` an
//! orthonormal basis of that plane,
//!
//! ```text
//! q(θ) = m + ρ (u cos θ + v sin θ)            satisfies h₁ = h₂ = 0 for every θ,
//! T(θ) = P(θ) − P₀ = w + U cos θ + V sin θ    (world; w = c + L⁻¹m − P₀, U = ρL⁻¹u, V = ρL⁻¹v)
//! ```
//!
//! so the constrained 3-D problem is the 1-D maximisation of
//! `F(θ) = a·T(θ) / ‖T(θ)‖` over the circle. The cosine is taken in the WORLD frame
//! (`L` does not preserve angles): `T(θ)` traces the contact *ellipse* `L⁻¹(circle)`.
//!
//! # Solving it
//!
//! `F′(θ) = g(θ) / ‖T‖³` with `g = (a·T′)‖T‖² − (a·T)(T·T′)`, a trigonometric
//! polynomial of degree 3 (a degree-1 factor times a degree-2 one). Its seven Fourier
//! coefficients are read exactly off seven equally spaced samples (a discrete Fourier
//! transform resolves degrees 0…3 from 7 samples without aliasing). With the half-angle
//! substitution `t = tan((θ − θ₀)/2)`, `(1 + t²)³ g` is a real polynomial of degree 6
//! (`cos kθ + i sin kθ = (1 + i t)^{2k} / (1 + t²)^k`), whose roots are the eigenvalues
//! of its companion matrix. `θ₀` is chosen so that `θ₀ + π` (`t = ∞`) is the sample of
//! largest `|g|`, which keeps the leading coefficient away from zero. Every near-real
//! root is polished by Newton's method on `g`; the candidates (the roots, the seven
//! samples and `θ = 0`) are compared by `F` and the best kept. All critical points of
//! `F` are roots of `g`, so this is the global maximum, not a local one: `F` can have
//! two local maxima (a heading inside the tangent cone of an elongated obstacle has a
//! nearest edge on each side), and a local search could end on the wrong one.
//!
//! `F` is constant (every tangent equally good) when the heading is the axis of a
//! circular tangent cone, e.g. a sphere dead ahead; and two maxima tie for an obstacle
//! symmetric about the heading. Ties resolve to the first maximiser from `θ = 0`, the
//! contact point on the side of `e₃ × a` (the heading's horizontal left; for a sphere,
//! exactly the leftmost tangent), as [`crate::safe_direction`] passes symmetric
//! obstacles on the left.
//!
//! The problem always has a solution for `P₀` outside `E`, whether or not `a` hits `E`:
//! when it misses, the answer is the tangent nearest the heading, which is then the
//! direction of the projection of `a` on the (convex) tangent cone. Whether it hits is
//! [`heading_intersects`], which gives the sign `Γ` of the avoidance law (eq.
//! `equ:ch4:navigationLaw3D`).
//!
//! [`random_tangent_direction`] draws `θ` uniformly (a uniformly random point of the
//! contact circle in the normalised frame), as the thesis's single-obstacle figure
//! (`fig:ch4:simSingle`) does with "random choices of `T_i`".

use std::f64::consts::{PI, TAU};

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::Vec3;
use aviary_interfaces::nalgebra::{SMatrix, Schur};
use rand::Rng;

/// `P₀` must satisfy `h₁(P₀) > OUTSIDE_MARGIN` (strictly outside `E`).
const OUTSIDE_MARGIN: f64 = 1e-9;
/// Cosines within this of the best are ties (resolved by `θ` order).
const TIE: f64 = 1e-12;
/// `g` counts as identically zero when its coefficients are below this fraction of
/// `(‖w‖ + ‖U‖ + ‖V‖)³`.
const FLAT: f64 = 1e-13;
/// Newton steps polishing each root.
const NEWTON_STEPS: usize = 8;

/// A tangent from `P₀` to an ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentDirection {
    /// `T_i / ‖T_i‖` [-], unit, world ENU.
    pub direction: Vec3,
    /// The touching point `P` [m], world (`h₁(P) = h₂(P) = 0`).
    pub point: Vec3,
    /// `cos∠(T_i, a)` [-] for the given heading.
    pub cosine: f64,
    /// The point's angle on the [`ContactCircle`] [rad], in `[0, 2π)`.
    pub angle: f64,
}

/// Why no tangent direction was computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TangentError {
    /// `P₀` is inside or on the ellipsoid: no tangent line from it exists.
    #[error("P0 is not outside the ellipsoid (h1(P0) = {implicit}): no tangent exists")]
    NotOutside {
        /// `h₁(P₀)` [-] (≤ 1e-9).
        implicit: f64,
    },
    /// An input vector has a NaN or infinite component.
    #[error("{what} is not finite")]
    NonFinite {
        /// `p0` or `heading`.
        what: &'static str,
    },
    /// The heading is the zero vector.
    #[error("the heading is zero")]
    ZeroHeading,
}

/// The contact circle of the tangent cone from `P₀` to an ellipsoid, parametrised by
/// `θ` (module doc): `P(θ) = centre + U cos θ + V sin θ`, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactCircle {
    apex: Vec3,
    centre: Vec3,
    u: Vec3,
    v: Vec3,
}

/// Unit "left" of the unit `a`: `e₃ × a`, or `+y` made ⟂ `a` when `a` is vertical.
fn left_of(a: &Vec3) -> Vec3 {
    Vec3::z()
        .cross(a)
        .try_normalize(1e-6)
        .or_else(|| (Vec3::y() - a * a.y).try_normalize(1e-6))
        .unwrap_or_else(Vec3::x)
}

fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl ContactCircle {
    /// The contact circle from `p0` [m] (world, outside `e`); `θ = 0` is the contact
    /// point on the side of the world direction `reference` (any length; a zero or
    /// non-finite one picks an arbitrary side).
    pub fn new(e: &Ellipsoid, p0: &Vec3, reference: &Vec3) -> Result<Self, TangentError> {
        if !finite(p0) {
            return Err(TangentError::NonFinite { what: "p0" });
        }
        let to_unit = |d: &Vec3| {
            e.rotation
                .inverse_transform_vector(d)
                .component_div(&e.semi_axes)
        };
        let from_unit = |q: &Vec3| e.rotation * q.component_mul(&e.semi_axes);
        let q0 = to_unit(&(p0 - e.center));
        let n2 = q0.norm_squared();
        let implicit = n2 - 1.0;
        if implicit.is_nan() || implicit <= OUTSIDE_MARGIN {
            return Err(TangentError::NotOutside { implicit });
        }
        let axis = q0 / n2.sqrt();
        let rho = (1.0 - 1.0 / n2).sqrt();
        let r = if finite(reference) {
            to_unit(reference)
        } else {
            Vec3::zeros()
        };
        let u = (r - axis * axis.dot(&r))
            .try_normalize(1e-9)
            .unwrap_or_else(|| {
                // Any perpendicular: the basis axis least aligned with `axis`.
                let k = axis.iamin();
                let mut b = Vec3::zeros();
                b[k] = 1.0;
                (b - axis * axis[k]).normalize()
            });
        let v = axis.cross(&u);
        Ok(Self {
            apex: *p0,
            centre: e.center + from_unit(&(q0 / n2)),
            u: from_unit(&(u * rho)),
            v: from_unit(&(v * rho)),
        })
    }

    /// The touching point `P(θ)` [m], world.
    pub fn point(&self, theta: f64) -> Vec3 {
        self.centre + self.u * theta.cos() + self.v * theta.sin()
    }

    /// `T(θ) = P(θ) − P₀` [m].
    fn chord(&self, theta: f64) -> Vec3 {
        self.point(theta) - self.apex
    }

    /// The tangent through `P(θ)` and its cosine with the unit `heading`.
    pub fn tangent(&self, theta: f64, heading: &Vec3) -> TangentDirection {
        let point = self.point(theta);
        let t = point - self.apex;
        // |T| ≥ the distance from P₀ to E > 0, so the division is safe.
        let direction = t / t.norm();
        TangentDirection {
            direction,
            point,
            cosine: direction.dot(heading),
            angle: theta.rem_euclid(TAU),
        }
    }

    /// `F(θ) = a·T/‖T‖`.
    fn cosine(&self, theta: f64, a: &Vec3) -> f64 {
        let t = self.chord(theta);
        t.dot(a) / t.norm()
    }

    /// `g(θ) = (a·T′)‖T‖² − (a·T)(T·T′)` (∝ F′).
    fn g(&self, theta: f64, a: &Vec3) -> f64 {
        let (s, c) = theta.sin_cos();
        let t = self.centre - self.apex + self.u * c + self.v * s;
        let dt = self.v * c - self.u * s;
        a.dot(&dt) * t.norm_squared() - a.dot(&t) * t.dot(&dt)
    }

    /// Scale of `g` [m³] for the flatness test.
    fn g_scale(&self) -> f64 {
        ((self.centre - self.apex).norm() + self.u.norm() + self.v.norm()).powi(3)
    }
}

/// A degree-3 trigonometric polynomial `A₀ + Σₖ Aₖ cos kθ + Bₖ sin kθ`.
#[derive(Debug, Clone, Copy)]
struct Trig3 {
    a: [f64; 4],
    b: [f64; 4],
}

impl Trig3 {
    /// Exact coefficients from the samples `g(2πj/7)`, j = 0…6.
    fn from_samples(samples: &[f64; 7]) -> Self {
        let mut a = [0.0; 4];
        let mut b = [0.0; 4];
        for (j, g) in samples.iter().enumerate() {
            let th = TAU * j as f64 / 7.0;
            for k in 0..4 {
                let (s, c) = (k as f64 * th).sin_cos();
                let w = if k == 0 { 1.0 / 7.0 } else { 2.0 / 7.0 };
                a[k] += w * g * c;
                b[k] += w * g * s;
            }
        }
        b[0] = 0.0;
        Self { a, b }
    }

    /// `(g(θ), g′(θ))`.
    fn eval(&self, theta: f64) -> (f64, f64) {
        let mut g = 0.0;
        let mut dg = 0.0;
        for k in 0..4 {
            let kf = k as f64;
            let (s, c) = (kf * theta).sin_cos();
            g += self.a[k] * c + self.b[k] * s;
            dg += kf * (self.b[k] * c - self.a[k] * s);
        }
        (g, dg)
    }

    /// The same polynomial in `σ = θ − θ₀`.
    fn shifted(&self, theta0: f64) -> Self {
        let mut out = *self;
        for k in 1..4 {
            let (s, c) = (k as f64 * theta0).sin_cos();
            out.a[k] = self.a[k] * c + self.b[k] * s;
            out.b[k] = self.b[k] * c - self.a[k] * s;
        }
        out
    }

    /// Coefficients (ascending powers of `t`) of `(1 + t²)³ g(2 atan t)`.
    fn half_angle_polynomial(&self) -> [f64; 7] {
        fn mul(p: &[f64], q: &[f64]) -> Vec<f64> {
            let mut r = vec![0.0; p.len() + q.len() - 1];
            for (i, x) in p.iter().enumerate() {
                for (j, y) in q.iter().enumerate() {
                    r[i + j] += x * y;
                }
            }
            r
        }
        let one_plus_t2 = [1.0, 0.0, 1.0];
        let mut out = [0.0; 7];
        // (1 + i t)^{2k} = c_k + i s_k, stepping by (1 + i t)² = (1 − t²) + i 2t.
        let (mut ck, mut sk) = (vec![1.0], vec![0.0]);
        for k in 0..4 {
            let mut term: Vec<f64> = (0..ck.len())
                .map(|i| self.a[k] * ck[i] + self.b[k] * sk[i])
                .collect();
            for _ in k..3 {
                term = mul(&term, &one_plus_t2);
            }
            for (i, x) in term.iter().enumerate() {
                out[i] += x;
            }
            let step_re = [1.0, 0.0, -1.0];
            let step_im = [0.0, 2.0];
            let re = sub(&mul(&ck, &step_re), &mul(&sk, &step_im));
            let im = add(&mul(&sk, &step_re), &mul(&ck, &step_im));
            ck = re;
            sk = im;
        }
        fn add(p: &[f64], q: &[f64]) -> Vec<f64> {
            (0..p.len().max(q.len()))
                .map(|i| p.get(i).unwrap_or(&0.0) + q.get(i).unwrap_or(&0.0))
                .collect()
        }
        fn sub(p: &[f64], q: &[f64]) -> Vec<f64> {
            (0..p.len().max(q.len()))
                .map(|i| p.get(i).unwrap_or(&0.0) - q.get(i).unwrap_or(&0.0))
                .collect()
        }
        out
    }
}

/// Near-real roots of the polynomial `p` (ascending coefficients, `p[6] ≠ 0`).
fn real_roots(p: &[f64; 7]) -> Vec<f64> {
    let mut companion = SMatrix::<f64, 6, 6>::zeros();
    for i in 1..6 {
        companion[(i, i - 1)] = 1.0;
    }
    for i in 0..6 {
        companion[(i, 5)] = -p[i] / p[6];
    }
    if !companion.iter().all(|x| x.is_finite()) {
        return Vec::new();
    }
    let Some(schur) = Schur::try_new(companion, f64::EPSILON, 10_000) else {
        return Vec::new();
    };
    schur
        .complex_eigenvalues()
        .iter()
        // Double roots split into pairs with imaginary parts ~ √ε: keep those too, the
        // candidates are judged by F anyway.
        .filter(|z| z.re.is_finite() && z.im.abs() <= 1e-4 * (1.0 + z.re.abs()))
        .map(|z| z.re)
        .collect()
}

fn checked_heading(heading: &Vec3) -> Result<Vec3, TangentError> {
    if !finite(heading) {
        return Err(TangentError::NonFinite { what: "heading" });
    }
    heading
        .try_normalize(0.0)
        .filter(finite)
        .ok_or(TangentError::ZeroHeading)
}

/// `T_i` of eq. `equ:ch4:optProblem`: the tangent from `p0` [m] (world, outside `e`) to
/// `e` that makes the smallest angle with `heading` (`a(τ)`, any non-zero length); see
/// the module doc for the method and the tie rule.
pub fn tangent_direction(
    e: &Ellipsoid,
    p0: &Vec3,
    heading: &Vec3,
) -> Result<TangentDirection, TangentError> {
    let a = checked_heading(heading)?;
    let circle = ContactCircle::new(e, p0, &left_of(&a))?;
    let samples: [f64; 7] = std::array::from_fn(|j| circle.g(TAU * j as f64 / 7.0, &a));

    // Candidates: θ = 0 first (the tie rule), the samples, the roots of g.
    let mut candidates: Vec<f64> = (0..7).map(|j| TAU * j as f64 / 7.0).collect();
    let largest = samples.iter().fold(0.0_f64, |m, g| m.max(g.abs()));
    if largest > FLAT * circle.g_scale() {
        let trig = Trig3::from_samples(&samples);
        let far = (0..7)
            .max_by(|&i, &j| samples[i].abs().total_cmp(&samples[j].abs()))
            .unwrap_or(0);
        // t = ∞ at the sample of largest |g|: θ₀ = θ_far − π.
        let theta0 = TAU * far as f64 / 7.0 - PI;
        let poly = trig.shifted(theta0).half_angle_polynomial();
        for t in real_roots(&poly) {
            let mut theta = theta0 + 2.0 * t.atan();
            let start = circle.cosine(theta, &a);
            let mut polished = theta;
            for _ in 0..NEWTON_STEPS {
                let (g, dg) = trig.eval(polished);
                if dg.is_nan() || dg == 0.0 {
                    break;
                }
                let step = (g / dg).clamp(-0.5, 0.5);
                polished -= step;
                if step.abs() < 1e-15 {
                    break;
                }
            }
            if polished.is_finite() && circle.cosine(polished, &a) >= start {
                theta = polished;
            }
            candidates.push(theta.rem_euclid(TAU));
        }
    }
    let scored: Vec<(f64, f64)> = candidates
        .iter()
        .map(|&th| (th.rem_euclid(TAU), circle.cosine(th, &a)))
        .filter(|(th, f)| th.is_finite() && f.is_finite())
        .collect();
    let best = scored.iter().map(|s| s.1).fold(f64::NEG_INFINITY, f64::max);
    let theta = scored
        .iter()
        .filter(|s| s.1 >= best - TIE)
        .map(|s| s.0)
        .fold(f64::INFINITY, f64::min);
    let theta = if theta.is_finite() { theta } else { 0.0 };
    Ok(circle.tangent(theta, &a))
}

/// A uniformly random tangent from `p0` [m] to `e`: `θ` uniform on the contact circle
/// (normalised frame), drawn from `rng`; the cosine is reported for `heading`
/// (`a(τ)`, any non-zero length).
pub fn random_tangent_direction<R: Rng + ?Sized>(
    e: &Ellipsoid,
    p0: &Vec3,
    heading: &Vec3,
    rng: &mut R,
) -> Result<TangentDirection, TangentError> {
    let a = checked_heading(heading)?;
    let circle = ContactCircle::new(e, p0, &left_of(&a))?;
    let theta = rng.random::<f64>() * TAU;
    Ok(circle.tangent(theta, &a))
}

/// Does the ray `p0 + t·heading`, `t > 0`, meet the (solid) ellipsoid? True when `p0`
/// is inside; false for non-finite input or a zero heading. This is the test of `Γ` in
/// the avoidance law (eq. `equ:ch4:navigationLaw3D`: `Γ = 1` iff `a(τ)` intersects
/// `O_i`).
pub fn heading_intersects(e: &Ellipsoid, p0: &Vec3, heading: &Vec3) -> bool {
    if !(finite(p0) && finite(heading)) {
        return false;
    }
    matches!(e.ray_interval(p0, heading), Some((_, t_exit)) if t_exit > 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_angle_polynomial_matches_the_trigonometric_one() {
        let trig = Trig3 {
            a: [0.3, -1.1, 0.7, 0.25],
            b: [0.0, 0.4, -0.9, 1.3],
        };
        let p = trig.half_angle_polynomial();
        for t in [-3.0, -0.7, 0.0, 0.4, 2.5] {
            let th = 2.0 * f64::atan(t);
            let horner = p.iter().rev().fold(0.0, |acc, c| acc * t + c);
            let expect = (1.0 + t * t).powi(3) * trig.eval(th).0;
            assert!(
                (horner - expect).abs() < 1e-10 * (1.0 + expect.abs()),
                "{t}"
            );
        }
    }

    #[test]
    fn fourier_coefficients_are_exact_and_shift_consistently() {
        let trig = Trig3 {
            a: [0.3, -1.1, 0.7, 0.25],
            b: [0.0, 0.4, -0.9, 1.3],
        };
        let samples: [f64; 7] = std::array::from_fn(|j| trig.eval(TAU * j as f64 / 7.0).0);
        let back = Trig3::from_samples(&samples);
        for k in 0..4 {
            assert!((back.a[k] - trig.a[k]).abs() < 1e-14);
            assert!((back.b[k] - trig.b[k]).abs() < 1e-14);
        }
        let shifted = trig.shifted(0.8);
        for s in [0.0, 1.0, 4.0] {
            assert!((shifted.eval(s).0 - trig.eval(s + 0.8).0).abs() < 1e-13);
        }
    }
}
