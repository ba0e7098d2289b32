//! An ellipsoid for one obstacle's points (thesis ch. 4, remark `rem:Ti`: "determine a
//! bounding shape for the obstacles based on distance measurements … such as an
//! ellipsoid", the `E` of eq. `equ:ch4:ellipsoid` that [`crate::tangent_direction`]
//! needs).
//!
//! # Method
//!
//! A depth camera sees only the side of an obstacle that faces it, so the shape must be
//! *extrapolated* from a partial view. Two estimators are used, in this order:
//!
//! 1. **Least-squares ellipsoid-specific fit** (Q. Li, J. G. Griffiths, "Least squares
//!    ellipsoid specific fitting", Geometric Modeling and Processing 2004). With the
//!    quadric `Q(x) = a x² + b y² + c z² + 2f yz + 2g xz + 2h xy + 2p x + 2q y + 2r z + d`,
//!    `v = [a b c f g h | p q r d]` and the design rows `D(x) = [x² y² z² 2yz 2xz 2xy |
//!    2x 2y 2z 1]`, it minimises the algebraic residual `vᵀSv = Σ Q(xᵢ)²`
//!    (`S = Σ D Dᵀ`) subject to `k J − I² = 1`, where `I = a + b + c` and
//!    `J = ab + bc + ca − f² − g² − h²` are invariants of the quadratic part. For `k = 4`
//!    every solution is an ellipsoid (the constraint implies a definite quadratic part);
//!    it admits only ellipsoids with axis ratios below ≈ 2, and larger `k` admits more
//!    elongated ones (a pancake of axis ratio ρ needs `k ≳ ρ²/2`) but no longer
//!    guarantees an ellipsoid. Eliminating the linear part (`v₂ = −S₂₂⁻¹S₂₁v₁`) leaves
//!    the 6×6 generalised eigenproblem `C_k v₁ = μ M v₁` with `M = S₁₁ − S₁₂S₂₂⁻¹S₂₁`,
//!    solved symmetrically as the eigenproblem of `Wᵀ C_k W` with `W = U Σ^{−1/2}`
//!    (`M = U Σ Uᵀ`, eigenvalues floored at 1e-14 of the largest, so noise-free points
//!    whose exact quadric makes `M` singular are fitted exactly); the largest `μ > 0`
//!    gives the fit. Li & Griffiths search the largest `k` that still gives an ellipsoid
//!    by bisection; here `k` runs over the ladder 4, 8, …, 16384 and the ellipsoid of
//!    smallest *Taubin* residual `vᵀSv / vᵀGv` (G. Taubin, "Estimation of planar
//!    curves, surfaces, and nonplanar space curves defined by implicit equations",
//!    IEEE TPAMI 1991; `G = Σ JᵀJ`, `J = ∂∇Q/∂v`) is kept. Unlike `vᵀSv`, that ratio
//!    does not depend on how `v` is normalised, so fits for different `k` compare; it
//!    is the first-order mean squared distance of the points to the surface. The points
//!    are first centred and scaled to unit RMS radius (conditioning).
//! 2. **Minimum-volume enclosing ellipsoid** (MVEE) when the fit is unusable: no `k`
//!    gives an ellipsoid, or its longest semi-axis exceeds
//!    [`EllipsoidFitParams::max_axis_to_extent`] times the points' extent (a flat view,
//!    e.g. a wall: the thesis's "large obstacle for which an edge cannot be detected"),
//!    or enclosing every point would scale it by more than
//!    [`EllipsoidFitParams::max_inflation`] (the points do not look like one ellipsoid),
//!    or `M` has more than one (near-)null direction (the points lie on a pencil of
//!    quadrics, e.g. fewer than nine distinct points). Khachiyan's barycentric
//!    coordinate-ascent algorithm (L. G. Khachiyan, "Rounding of polytopes in the real
//!    number model of computation", Math. Oper. Res. 1996; analysed by M. J. Todd,
//!    E. A. Yıldırım, "On Khachiyan's algorithm for the computation of minimum-volume
//!    enclosing ellipsoids", Discrete Appl. Math. 2007) runs on an active set: the
//!    extreme points along 26 directions in the points' whitened (PCA) frame, plus the
//!    worst violators of each round, until every point is inside; the result is then
//!    scaled about its centre so that the farthest point lies on the surface.
//!
//! # What the result means
//!
//! - [`FitMethod::LeastSquares`]: the points lie *on* the surface (to the residual); the
//!   unseen side is the fit's extrapolation. With
//!   [`EllipsoidFitParams::enclose_points`] (default) the ellipsoid is then scaled about
//!   its centre just enough that every point is inside or on it (a bound of what was
//!   seen, as the avoidance law wants; [`EllipsoidFit::inflation`] says by how much).
//! - [`FitMethod::MinimumVolumeBound`]: the smallest ellipsoid (to ≈ 1e-4 in volume)
//!   holding every point, farthest point on the surface. It bounds the seen points only:
//!   for a partial view it is flat on the unseen side.
//!
//! No NaN escapes: non-finite input, fewer than [`MIN_FIT_POINTS`] points and
//! collinear/coplanar points are errors; every intermediate failure falls back or
//! errors.

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::{Mat3, Rot3, Vec3};
use aviary_interfaces::nalgebra::{Matrix4, Matrix6, SMatrix, SVector, SymmetricEigen, Vector4};

type Mat10 = SMatrix<f64, 10, 10>;
type Vec10 = SVector<f64, 10>;

/// Fewest points [`fit_ellipsoid`] accepts: an ellipsoid has nine degrees of freedom.
pub const MIN_FIT_POINTS: usize = 9;

/// The `k` ladder of the ellipsoid-specific constraint `k J − I² = 1`.
const K_LADDER: [f64; 13] = [
    4.0, 8.0, 16.0, 32.0, 64.0, 128.0, 256.0, 512.0, 1024.0, 2048.0, 4096.0, 8192.0, 16384.0,
];
/// Points whose covariance has a principal variance below this fraction of the
/// largest are coplanar or collinear (flatter than 1 µm per metre).
const MIN_FLATNESS_SQ: f64 = 1e-12;
/// Eigenvalues of `M` below this fraction of the largest count as null.
const NULL_EIGEN: f64 = 1e-10;
/// Floor of `M`'s eigenvalues in the whitening, relative to the largest.
const EIGEN_FLOOR: f64 = 1e-14;
/// Khachiyan stops when no point is farther out than `(1 + MVEE_TOL)` in the lifted
/// metric (volume within ≈ `MVEE_TOL` of the minimum).
const MVEE_TOL: f64 = 1e-4;
const MVEE_MAX_ITER: usize = 20_000;
const MVEE_MAX_ROUNDS: usize = 16;
const MVEE_ADD_PER_ROUND: usize = 64;

/// Fit parameters. `Copy`; check with [`EllipsoidFitParams::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipsoidFitParams {
    /// A least-squares fit whose longest semi-axis exceeds this many times the points'
    /// extent (largest distance of a point from their centroid) is rejected for the
    /// bound [-], > 0. Default 4: a camera at the ch. 4 switching distance `C = 2.5 m`
    /// sees a 0.5 m sphere over ≈ 80° around its axis (semi-axis ≈ 1 × extent) and a
    /// 5–7 m ellipsoid (the thesis's single obstacle) over a 87° × 58° window
    /// (semi-axis ≈ 2 × extent); a wall fits a far larger "ellipsoid".
    pub max_axis_to_extent: f64,
    /// A least-squares fit that must be scaled by more than this to enclose every point
    /// is rejected for the bound [-], ≥ 1. Default 1.25: with 1 cm noise on partial
    /// views of 0.3–2 m obstacles the fits needed 1.02–1.09 (tests); 1.25 means a point
    /// lies a quarter of the size outside the fit, which then no longer describes the
    /// points.
    pub max_inflation: f64,
    /// Scale an accepted least-squares fit about its centre until every point is inside
    /// or on it. Default true (the avoidance law wants a bound; false keeps the plain
    /// fit, e.g. to compare it with a known shape).
    pub enclose_points: bool,
}

impl Default for EllipsoidFitParams {
    fn default() -> Self {
        Self {
            max_axis_to_extent: 4.0,
            max_inflation: 1.25,
            enclose_points: true,
        }
    }
}

/// An [`EllipsoidFitParams`] field out of its range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EllipsoidFitParamsError {
    /// `field` holds `value`, which violates `requirement`.
    #[error("EllipsoidFitParams.{field} = {value}: must be {requirement}")]
    Invalid {
        /// Name of the offending field, e.g. `max_inflation`.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The violated requirement.
        requirement: &'static str,
    },
}

impl EllipsoidFitParams {
    /// Checks every field; the error names the first offending one.
    pub fn validate(&self) -> Result<(), EllipsoidFitParamsError> {
        let a = self.max_axis_to_extent;
        if !(a.is_finite() && a > 0.0) {
            return Err(EllipsoidFitParamsError::Invalid {
                field: "max_axis_to_extent",
                value: a,
                requirement: "finite and > 0",
            });
        }
        let i = self.max_inflation;
        if !(i.is_finite() && i >= 1.0) {
            return Err(EllipsoidFitParamsError::Invalid {
                field: "max_inflation",
                value: i,
                requirement: "finite and >= 1",
            });
        }
        Ok(())
    }
}

/// Which estimator produced an [`EllipsoidFit`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum FitMethod {
    /// Li & Griffiths least-squares ellipsoid-specific fit with constraint parameter
    /// `k` [-] (points on the surface; see the module doc).
    LeastSquares {
        /// The `k` of `k J − I² = 1` whose fit was kept.
        k: f64,
    },
    /// Minimum-volume enclosing ellipsoid (points inside, the farthest on the surface).
    MinimumVolumeBound,
}

/// An ellipsoid for a point set and how well it describes the points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipsoidFit {
    /// The ellipsoid, world frame (after the enclosing scale, if any).
    pub ellipsoid: Ellipsoid,
    /// Which estimator produced it.
    pub method: FitMethod,
    /// RMS distance of the points to the estimated surface, before any enclosing scale
    /// [m] (first-order, Sampson, distance `|h₁| / ‖∇h₁‖`, capped by the distance along
    /// the ray from the centre; equal to the Euclidean distance to O(d²/size)). For
    /// the bound, how far inside the points lie on average.
    pub rms_residual: f64,
    /// Factor the least-squares fit's semi-axes were multiplied by so that every point
    /// is inside [-] (≥ 1; 1 without [`EllipsoidFitParams::enclose_points`] and for the
    /// bound, which encloses by construction).
    pub inflation: f64,
    /// Number of points used.
    pub points: usize,
}

/// Why [`fit_ellipsoid`] gave no ellipsoid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum EllipsoidFitError {
    /// Fewer points than an ellipsoid has degrees of freedom.
    #[error("{found} points: an ellipsoid fit needs at least {needed}")]
    TooFewPoints {
        /// Points given.
        found: usize,
        /// [`MIN_FIT_POINTS`].
        needed: usize,
    },
    /// A point has a NaN or infinite coordinate.
    #[error("point {index} is not finite")]
    NonFinite {
        /// Index of the first offending point.
        index: usize,
    },
    /// The points span no volume (coincident, collinear or coplanar), or no estimate
    /// could be formed from them.
    #[error("degenerate points: smallest/largest principal spread {flatness:e}, no ellipsoid")]
    Degenerate {
        /// √(smallest / largest principal variance) of the points [-] (0 when
        /// coplanar).
        flatness: f64,
    },
    /// The parameters are invalid.
    #[error(transparent)]
    Params(#[from] EllipsoidFitParamsError),
}

/// Centring and scaling of the points to unit RMS radius: `q = (p − mean) / scale`.
#[derive(Debug, Clone, Copy)]
struct Frame {
    mean: Vec3,
    scale: f64,
}

impl Frame {
    fn to_unit(self, p: &Vec3) -> Vec3 {
        (p - self.mean) / self.scale
    }
}

/// The design row `D(q)`.
fn design(q: &Vec3) -> Vec10 {
    let (x, y, z) = (q.x, q.y, q.z);
    Vec10::from_column_slice(&[
        x * x,
        y * y,
        z * z,
        2.0 * y * z,
        2.0 * x * z,
        2.0 * x * y,
        2.0 * x,
        2.0 * y,
        2.0 * z,
        1.0,
    ])
}

/// Polynomial degree of each design entry (for rescaling `S`).
const DEGREE: [i32; 10] = [2, 2, 2, 2, 2, 2, 1, 1, 1, 0];

/// `S = Σ D Dᵀ` of the centred points, the normalising frame and the points' extent
/// [m]. `None` when the points do not spread (all coincident) or overflow.
fn scatter(points: &[Vec3]) -> Option<(Mat10, Frame, f64)> {
    let origin = points[0];
    let n = points.len() as f64;
    let mean = origin + points.iter().map(|p| p - origin).sum::<Vec3>() / n;
    let mut s = Mat10::zeros();
    let mut extent2: f64 = 0.0;
    for p in points {
        let c = p - mean;
        extent2 = extent2.max(c.norm_squared());
        let d = design(&c);
        for j in 0..10 {
            for i in j..10 {
                s[(i, j)] += d[i] * d[j];
            }
        }
    }
    let radius2 = (s[(9, 0)] + s[(9, 1)] + s[(9, 2)]) / n; // lower triangle so far
    let scale = radius2.sqrt();
    if !(scale > 0.0 && scale.is_finite() && extent2.is_finite()) {
        return None;
    }
    for j in 0..10 {
        for i in j..10 {
            let v = s[(i, j)] / scale.powi(DEGREE[i] + DEGREE[j]);
            s[(i, j)] = v;
            s[(j, i)] = v;
        }
    }
    s.iter()
        .all(|v| v.is_finite())
        .then_some((s, Frame { mean, scale }, extent2.sqrt()))
}

/// Taubin's gradient matrix `G = Σ JᵀJ` (`∇Q(q) = J(q) v`) from the moments in `S`.
fn gradient_scatter(s: &Mat10) -> Mat10 {
    // Moments of (x, y, z, 1), read off the last column of S.
    let m = Matrix4::new(
        s[(0, 9)],
        s[(5, 9)] / 2.0,
        s[(4, 9)] / 2.0,
        s[(6, 9)] / 2.0,
        s[(5, 9)] / 2.0,
        s[(1, 9)],
        s[(3, 9)] / 2.0,
        s[(7, 9)] / 2.0,
        s[(4, 9)] / 2.0,
        s[(3, 9)] / 2.0,
        s[(2, 9)],
        s[(8, 9)] / 2.0,
        s[(6, 9)] / 2.0,
        s[(7, 9)] / 2.0,
        s[(8, 9)] / 2.0,
        s[(9, 9)],
    );
    // Row r of J: entry k is 2 × basis function (0 = x, 1 = y, 2 = z, 3 = 1) or zero.
    const ROWS: [[(usize, usize); 4]; 3] = [
        [(0, 0), (4, 2), (5, 1), (6, 3)],
        [(1, 1), (3, 2), (5, 0), (7, 3)],
        [(2, 2), (3, 1), (4, 0), (8, 3)],
    ];
    let mut g = Mat10::zeros();
    for row in &ROWS {
        for &(k, bk) in row {
            for &(l, bl) in row {
                g[(k, l)] += 4.0 * m[(bk, bl)];
            }
        }
    }
    g
}

/// The 6×6 constraint matrix of `k J − I²` on `[a b c f g h]`.
fn constraint(k: f64) -> Matrix6<f64> {
    let o = k / 2.0 - 1.0;
    let mut c = Matrix6::zeros();
    for i in 0..3 {
        for j in 0..3 {
            c[(i, j)] = if i == j { -1.0 } else { o };
        }
        c[(i + 3, i + 3)] = -k;
    }
    c
}

/// Symmetric eigen decomposition with a bounded iteration count (nalgebra's `new`
/// iterates forever on NaN); `None` for non-finite input or no convergence.
macro_rules! symmetric_eigen_fn {
    ($name:ident, $n:literal) => {
        fn $name(
            m: SMatrix<f64, $n, $n>,
        ) -> Option<SymmetricEigen<f64, aviary_interfaces::nalgebra::Const<$n>>> {
            if !m.iter().all(|v| v.is_finite()) {
                return None;
            }
            SymmetricEigen::try_new(m, f64::EPSILON, 10_000)
        }
    };
}
symmetric_eigen_fn!(symmetric_eigen3, 3);
symmetric_eigen_fn!(symmetric_eigen6, 6);

/// Centre and semi-axes/rotation of `{ q : (q − c)ᵀ B (q − c) = 1 }` (unit frame),
/// mapped to the world. `None` unless `B` is positive definite and all is finite.
fn ellipsoid_from_shape(centre: &Vec3, shape: &Mat3, frame: Frame) -> Option<Ellipsoid> {
    let eig = symmetric_eigen3(0.5 * (shape + shape.transpose()))?;
    if !eig.eigenvalues.iter().all(|&l| l > 0.0) {
        return None;
    }
    let semi = eig.eigenvalues.map(|l| frame.scale / l.sqrt());
    let mut axes = eig.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.column_mut(2).neg_mut();
    }
    let centre = frame.mean + frame.scale * centre;
    Ellipsoid::new(centre, semi, Rot3::from_matrix_unchecked(axes)).ok()
}

/// The quadric `v` (unit frame) as an ellipsoid, if it is one.
fn quadric_to_ellipsoid(v: &Vec10, frame: Frame) -> Option<(Ellipsoid, Vec3)> {
    let a = Mat3::new(v[0], v[5], v[4], v[5], v[1], v[3], v[4], v[3], v[2]);
    let b = Vec3::new(v[6], v[7], v[8]);
    let eig = symmetric_eigen3(a)?;
    let largest = eig.eigenvalues.amax();
    if largest.is_nan() || largest <= 0.0 {
        return None;
    }
    let sign = eig.eigenvalues[0].signum();
    if !eig
        .eigenvalues
        .iter()
        .all(|&l| l.signum() == sign && l.abs() > 1e-12 * largest)
    {
        return None;
    }
    let inv = eig.eigenvectors
        * Mat3::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l))
        * eig.eigenvectors.transpose();
    let centre = -(inv * b);
    let r = -b.dot(&centre) - v[9];
    let rs = r * sign;
    if rs.is_nan() || rs <= 0.0 {
        return None; // empty (imaginary) ellipsoid
    }
    let shape = a / r;
    ellipsoid_from_shape(&centre, &shape, frame).map(|e| (e, centre))
}

/// Least-squares ellipsoid-specific fit (module doc, step 1): the ellipsoid of smallest
/// Taubin residual over the `k` ladder whose longest semi-axis is at most
/// `max_axis` [m], and its `k`.
fn least_squares(s: &Mat10, frame: Frame, max_axis: f64) -> Option<(Ellipsoid, f64)> {
    let s11: Matrix6<f64> = s.fixed_view::<6, 6>(0, 0).into_owned();
    let s12: SMatrix<f64, 6, 4> = s.fixed_view::<6, 4>(0, 6).into_owned();
    let s22: Matrix4<f64> = s.fixed_view::<4, 4>(6, 6).into_owned();
    let chol = s22.cholesky()?;
    let t = chol.solve(&s12.transpose()); // S₂₂⁻¹ S₂₁, 4×6
    let m = s11 - s12 * t;
    let m_eig = symmetric_eigen6(0.5 * (m + m.transpose()))?;
    let largest = m_eig.eigenvalues.amax();
    if largest.is_nan() || largest <= 0.0 {
        return None;
    }
    let nulls = m_eig
        .eigenvalues
        .iter()
        .filter(|&&l| l <= NULL_EIGEN * largest)
        .count();
    if nulls > 1 {
        return None; // a pencil of quadrics fits: underdetermined
    }
    let w = m_eig.eigenvectors
        * Matrix6::from_diagonal(
            &m_eig
                .eigenvalues
                .map(|l| 1.0 / l.max(EIGEN_FLOOR * largest).sqrt()),
        );
    let g = gradient_scatter(s);
    let mut best: Option<(f64, Ellipsoid, f64)> = None;
    for k in K_LADDER {
        let n = w.transpose() * constraint(k) * w;
        let Some(eig) = symmetric_eigen6(0.5 * (n + n.transpose())) else {
            continue;
        };
        let top = eig.eigenvalues.imax();
        let mu = eig.eigenvalues[top];
        if mu.is_nan() || mu <= 0.0 {
            continue;
        }
        let v1 = w * eig.eigenvectors.column(top);
        let v2 = -(t * v1);
        let mut v = Vec10::zeros();
        v.fixed_rows_mut::<6>(0).copy_from(&v1);
        v.fixed_rows_mut::<4>(6).copy_from(&v2);
        let Some((e, _)) = quadric_to_ellipsoid(&v, frame) else {
            continue;
        };
        if e.semi_axes.max() > max_axis {
            continue;
        }
        let residual = (v.transpose() * s * v)[0] / (v.transpose() * g * v)[0];
        if !residual.is_finite() {
            continue;
        }
        if best.as_ref().is_none_or(|b| residual < b.0) {
            best = Some((residual, e, k));
        }
    }
    best.map(|(_, e, k)| (e, k))
}

/// Khachiyan's algorithm with Todd & Yıldırım's away steps (their "WA-TY") on `pts`
/// (whitened frame): centre `c` and shape `A` with `(x − c)ᵀ A (x − c) ≤ 1 + O(MVEE_TOL)`
/// for every point. In the lifted points `qᵢ = (xᵢ, 1)` with weights `u` (Σu = 1) and
/// `X = Σ uᵢ qᵢ qᵢᵀ`, `Mᵢ = qᵢᵀ X⁻¹ qᵢ` is at most `d + 1 = 4` at the optimum for every
/// point and equal for the weighted ones; each step moves weight towards the point of
/// largest `Mᵢ` or away from the weighted point of smallest `Mᵢ`, whichever violates
/// more, by the exact line-search step.
fn khachiyan(pts: &[Vec3]) -> Option<(Vec3, Mat3)> {
    let lifted: Vec<Vector4<f64>> = pts.iter().map(|p| p.push(1.0)).collect();
    let m = lifted.len();
    let mut u = vec![1.0 / m as f64; m];
    let mut x: Matrix4<f64> = lifted
        .iter()
        .map(|q| q * q.transpose())
        .sum::<Matrix4<f64>>()
        / m as f64;
    for _ in 0..MVEE_MAX_ITER {
        let x_inv = x.cholesky()?.inverse();
        let dist: Vec<f64> = lifted.iter().map(|q| q.dot(&(x_inv * q))).collect();
        let (j, mj) = dist
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::NEG_INFINITY),
                |b, (i, v)| if v > b.1 { (i, v) } else { b },
            );
        let (k, mk) = dist
            .iter()
            .copied()
            .enumerate()
            .filter(|&(i, _)| u[i] > 0.0)
            .fold(
                (0, f64::INFINITY),
                |b, (i, v)| if v < b.1 { (i, v) } else { b },
            );
        if !(mj.is_finite() && mk.is_finite()) {
            return None;
        }
        let (up, down) = (mj / 4.0 - 1.0, 1.0 - mk / 4.0);
        if up <= MVEE_TOL && down <= MVEE_TOL {
            break;
        }
        if up > down {
            let step = (mj - 4.0) / (4.0 * (mj - 1.0));
            for ui in &mut u {
                *ui *= 1.0 - step;
            }
            u[j] += step;
            x = x * (1.0 - step) + lifted[j] * lifted[j].transpose() * step;
        } else {
            let step = ((4.0 - mk) / (4.0 * (mk - 1.0))).min(u[k] / (1.0 - u[k]));
            if !(step > 0.0 && step.is_finite()) {
                break;
            }
            for ui in &mut u {
                *ui *= 1.0 + step;
            }
            u[k] = (u[k] - step).max(0.0);
            x = x * (1.0 + step) - lifted[k] * lifted[k].transpose() * step;
        }
    }
    let c: Vec3 = pts.iter().zip(&u).map(|(p, ui)| p * *ui).sum();
    let spread: Mat3 = pts
        .iter()
        .zip(&u)
        .map(|(p, ui)| p * p.transpose() * *ui)
        .sum::<Mat3>()
        - c * c.transpose();
    let shape = spread.try_inverse()? / 3.0;
    Some((c, shape))
}

/// Minimum-volume enclosing ellipsoid of the points (module doc, step 2), farthest
/// point on the surface.
fn minimum_volume_bound(points: &[Vec3], frame: Frame, s: &Mat10) -> Option<Ellipsoid> {
    let n = points.len() as f64;
    let cov = Mat3::new(
        s[(0, 9)],
        s[(5, 9)] / 2.0,
        s[(4, 9)] / 2.0,
        s[(5, 9)] / 2.0,
        s[(1, 9)],
        s[(3, 9)] / 2.0,
        s[(4, 9)] / 2.0,
        s[(3, 9)] / 2.0,
        s[(2, 9)],
    ) / n;
    let eig = symmetric_eigen3(cov)?;
    if !eig.eigenvalues.iter().all(|&l| l > 0.0) {
        return None;
    }
    // Whitening w = Λ^{-1/2} Vᵀ q and its inverse.
    let white = Mat3::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l.sqrt()))
        * eig.eigenvectors.transpose();
    let unwhite = eig.eigenvectors * Mat3::from_diagonal(&eig.eigenvalues.map(f64::sqrt));
    let w: Vec<Vec3> = points.iter().map(|p| white * frame.to_unit(p)).collect();

    let mut active: Vec<usize> = Vec::new();
    for dx in -1i32..=1 {
        for dy in -1i32..=1 {
            for dz in -1i32..=1 {
                if (dx, dy, dz) == (0, 0, 0) {
                    continue;
                }
                let d = Vec3::new(f64::from(dx), f64::from(dy), f64::from(dz));
                let (i, _) = w.iter().map(|p| p.dot(&d)).enumerate().fold(
                    (0, f64::NEG_INFINITY),
                    |b, (i, v)| if v > b.1 { (i, v) } else { b },
                );
                active.push(i);
            }
        }
    }
    active.sort_unstable();
    active.dedup();

    let mut result = None;
    for _ in 0..MVEE_MAX_ROUNDS {
        let subset: Vec<Vec3> = active.iter().map(|&i| w[i]).collect();
        let (c, a) = khachiyan(&subset)?;
        let dist: Vec<f64> = w.iter().map(|p| (p - c).dot(&(a * (p - c)))).collect();
        let worst = dist.iter().copied().fold(0.0_f64, f64::max);
        result = Some((c, a, worst));
        let mut violators: Vec<usize> = (0..w.len())
            .filter(|&i| dist[i] > 1.0 + MVEE_TOL && active.binary_search(&i).is_err())
            .collect();
        if violators.is_empty() {
            break;
        }
        violators.sort_unstable_by(|&i, &j| dist[j].total_cmp(&dist[i]).then(i.cmp(&j)));
        violators.truncate(MVEE_ADD_PER_ROUND);
        active.extend(violators);
        active.sort_unstable();
    }
    let (c, a, worst) = result?;
    if !(worst > 0.0 && worst.is_finite()) {
        return None;
    }
    // Back to the unit frame: (Wq − c)ᵀ A (Wq − c) = (q − W⁻¹c)ᵀ WᵀAW (q − W⁻¹c).
    let shape = white.transpose() * (a / worst) * white;
    ellipsoid_from_shape(&(unwhite * c), &shape, frame)
}

/// RMS first-order distance of the points to the surface of `e` [m], and the largest
/// `(h₁ + 1)` over the points (the squared factor that encloses them all).
fn assess(e: &Ellipsoid, points: &[Vec3]) -> (f64, f64) {
    let shortest = e.semi_axes.min();
    let mut sum2 = 0.0;
    let mut worst: f64 = 0.0;
    for p in points {
        let h = e.implicit(p);
        let rho2 = h + 1.0;
        worst = worst.max(rho2);
        let rho = rho2.max(0.0).sqrt();
        let radial = if rho > 1e-12 {
            (p - e.center).norm() * (rho - 1.0).abs() / rho
        } else {
            shortest
        };
        let grad = e.gradient(p).norm();
        let sampson = if grad > 0.0 { h.abs() / grad } else { radial };
        let d = sampson.min(radial);
        sum2 += d * d;
    }
    ((sum2 / points.len() as f64).sqrt(), worst)
}

/// Fits an ellipsoid to one obstacle's points [m] (world frame); see the module doc for
/// the method and the meaning of the result.
pub fn fit_ellipsoid(
    points: &[Vec3],
    params: &EllipsoidFitParams,
) -> Result<EllipsoidFit, EllipsoidFitError> {
    params.validate()?;
    if points.len() < MIN_FIT_POINTS {
        return Err(EllipsoidFitError::TooFewPoints {
            found: points.len(),
            needed: MIN_FIT_POINTS,
        });
    }
    if let Some(index) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(EllipsoidFitError::NonFinite { index });
    }
    let degenerate = |flatness| EllipsoidFitError::Degenerate { flatness };
    let (s, frame, extent) = scatter(points).ok_or(degenerate(0.0))?;
    let n = points.len() as f64;
    let cov = Mat3::new(
        s[(0, 9)],
        s[(5, 9)] / 2.0,
        s[(4, 9)] / 2.0,
        s[(5, 9)] / 2.0,
        s[(1, 9)],
        s[(3, 9)] / 2.0,
        s[(4, 9)] / 2.0,
        s[(3, 9)] / 2.0,
        s[(2, 9)],
    ) / n;
    let spread = symmetric_eigen3(cov).ok_or(degenerate(0.0))?.eigenvalues;
    let flatness_sq = (spread.min() / spread.max()).max(0.0);
    if flatness_sq.is_nan() || flatness_sq <= MIN_FLATNESS_SQ {
        return Err(degenerate(flatness_sq.sqrt()));
    }

    let max_axis = params.max_axis_to_extent * extent;
    if let Some((fit, k)) = least_squares(&s, frame, max_axis) {
        let (rms_residual, worst) = assess(&fit, points);
        let inflation = worst.sqrt().max(1.0);
        let accepted = if inflation > params.max_inflation {
            None
        } else if params.enclose_points && inflation > 1.0 {
            Ellipsoid::new(fit.center, fit.semi_axes * inflation, fit.rotation)
                .ok()
                .map(|grown| (grown, inflation))
        } else {
            Some((fit, 1.0))
        };
        if let Some((ellipsoid, inflation)) = accepted {
            return Ok(EllipsoidFit {
                ellipsoid,
                method: FitMethod::LeastSquares { k },
                rms_residual,
                inflation,
                points: points.len(),
            });
        }
    }
    let bound = minimum_volume_bound(points, frame, &s).ok_or(degenerate(flatness_sq.sqrt()))?;
    let (rms_residual, _) = assess(&bound, points);
    Ok(EllipsoidFit {
        ellipsoid: bound,
        method: FitMethod::MinimumVolumeBound,
        rms_residual,
        inflation: 1.0,
        points: points.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constraint_is_k_j_minus_i_squared() {
        let v = [0.3, -1.2, 0.7, 0.4, -0.5, 0.9];
        let vv = aviary_interfaces::nalgebra::Vector6::from_column_slice(&v);
        let k = 5.0;
        let i = v[0] + v[1] + v[2];
        let j = v[0] * v[1] + v[1] * v[2] + v[2] * v[0] - v[3] * v[3] - v[4] * v[4] - v[5] * v[5];
        let quad = (vv.transpose() * constraint(k) * vv)[0];
        assert!((quad - (k * j - i * i)).abs() < 1e-12, "{quad}");
    }

    #[test]
    fn gradient_scatter_matches_the_sum_of_gradient_products() {
        let pts = [
            Vec3::new(0.3, -0.2, 1.1),
            Vec3::new(-1.0, 0.5, 0.2),
            Vec3::new(0.7, 0.9, -0.4),
        ];
        let mut s = Mat10::zeros();
        let mut g = Mat10::zeros();
        for q in &pts {
            let d = design(q);
            s += d * d.transpose();
            let (x, y, z) = (q.x, q.y, q.z);
            let jx = Vec10::from_column_slice(&[
                2.0 * x,
                0.0,
                0.0,
                0.0,
                2.0 * z,
                2.0 * y,
                2.0,
                0.0,
                0.0,
                0.0,
            ]);
            let jy = Vec10::from_column_slice(&[
                0.0,
                2.0 * y,
                0.0,
                2.0 * z,
                0.0,
                2.0 * x,
                0.0,
                2.0,
                0.0,
                0.0,
            ]);
            let jz = Vec10::from_column_slice(&[
                0.0,
                0.0,
                2.0 * z,
                2.0 * y,
                2.0 * x,
                0.0,
                0.0,
                0.0,
                2.0,
                0.0,
            ]);
            g += jx * jx.transpose() + jy * jy.transpose() + jz * jz.transpose();
        }
        assert!((gradient_scatter(&s) - g).amax() < 1e-12);
    }
}
