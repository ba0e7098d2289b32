//! Exact closest point of an axis-aligned ellipsoid surface to a point, after
//! D. Eberly, "Distance from a Point to an Ellipse, an Ellipsoid, or a
//! Hyperellipsoid", Geometric Tools, 2013.
//!
//! With semi-axes sorted e₀ ≥ e₁ ≥ e₂ and the query reflected into the first octant
//! (y ≥ 0), the closest point x satisfies y − x = t ∇h₁(x)/2, i.e.
//! xᵢ = eᵢ² yᵢ / (t + eᵢ²). With s = t/e₂², rᵢ = (eᵢ/e₂)² and zᵢ = yᵢ/eᵢ, the
//! parameter s is the unique root in [z₂ − 1, ‖(r₀z₀, r₁z₁, z₂)‖ − 1] of the strictly
//! decreasing F(s) = Σᵢ (rᵢ zᵢ / (s + rᵢ))² − 1, found by bisection to the last bit.
//! Points on a coordinate plane (some yᵢ = 0) are the degenerate cases, reduced to
//! the ellipse problem or solved in closed form.

use crate::math::Vec3;

/// Enough halvings to exhaust an f64 interval (Eberly: digits − min_exponent).
const MAX_BISECTIONS: usize = 1100;

/// Closest surface point of { q : Σ (qᵢ/sᵢ)² = 1 } to `q` (both local, [m]).
pub(super) fn nearest_on_axis_aligned(semi_axes: &Vec3, q: &Vec3) -> Vec3 {
    // Sort axes by decreasing length (stable, so equal axes keep their order).
    let mut perm = [0usize, 1, 2];
    perm.sort_by(|&i, &j| semi_axes[j].total_cmp(&semi_axes[i]));
    let e = perm.map(|i| semi_axes[i]);
    let y = perm.map(|i| q[i].abs());
    let x = first_octant_3d(e, y);
    let mut out = Vec3::zeros();
    for (k, &i) in perm.iter().enumerate() {
        out[i] = x[k].copysign(q[i]);
    }
    out
}

/// e sorted decreasing (> 0), y ≥ 0: the closest point, also ≥ 0.
fn first_octant_3d(e: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    if y[2] > 0.0 {
        if y[1] > 0.0 {
            if y[0] > 0.0 {
                let g = (y[0] / e[0]).powi(2) + (y[1] / e[1]).powi(2) + (y[2] / e[2]).powi(2) - 1.0;
                if g == 0.0 {
                    return y;
                }
                off_surface(e, y, g)
            } else {
                let [x1, x2] = first_quadrant_2d([e[1], e[2]], [y[1], y[2]]);
                [0.0, x1, x2]
            }
        } else if y[0] > 0.0 {
            let [x0, x2] = first_quadrant_2d([e[0], e[2]], [y[0], y[2]]);
            [x0, 0.0, x2]
        } else {
            [0.0, 0.0, e[2]]
        }
    } else {
        // On the plane of the two longest axes: the closest point leaves the plane
        // only for points deep enough inside (the "evolute" region).
        let denom = [e[0] * e[0] - e[2] * e[2], e[1] * e[1] - e[2] * e[2]];
        let numer = [e[0] * y[0], e[1] * y[1]];
        if numer[0] < denom[0] && numer[1] < denom[1] {
            let xde = [numer[0] / denom[0], numer[1] / denom[1]];
            let discr = 1.0 - xde[0] * xde[0] - xde[1] * xde[1];
            if discr > 0.0 {
                return [e[0] * xde[0], e[1] * xde[1], e[2] * discr.sqrt()];
            }
        }
        let [x0, x1] = first_quadrant_2d([e[0], e[1]], [y[0], y[1]]);
        [x0, x1, 0.0]
    }
}

/// The ellipse case: e sorted decreasing (> 0), y ≥ 0.
fn first_quadrant_2d(e: [f64; 2], y: [f64; 2]) -> [f64; 2] {
    if y[1] > 0.0 {
        if y[0] > 0.0 {
            let g = (y[0] / e[0]).powi(2) + (y[1] / e[1]).powi(2) - 1.0;
            if g == 0.0 {
                return y;
            }
            off_surface(e, y, g)
        } else {
            [0.0, e[1]]
        }
    } else {
        let numer = e[0] * y[0];
        let denom = e[0] * e[0] - e[1] * e[1];
        if numer < denom {
            let xde = numer / denom;
            [e[0] * xde, e[1] * (1.0 - xde * xde).max(0.0).sqrt()]
        } else {
            [e[0], 0.0]
        }
    }
}

/// Closest point for y > 0 strictly off the surface (`g` = Σ zᵢ² − 1 ≠ 0), e sorted
/// decreasing. Solves F = 0 in the shifted variable u = s + 1 (so that the last
/// denominator is u itself and keeps full relative precision when the root is close
/// to the pole, i.e. for points near the shortest-axis plane deep inside):
/// F(u) = Σᵢ (nᵢ / (u + dᵢ))² − 1 with nᵢ = rᵢzᵢ, dᵢ = rᵢ − 1 ≥ 0, d_{N−1} = 0, is
/// strictly decreasing on u > 0, F(z_{N−1}) ≥ 0 and F(‖n‖) ≤ 0; then
/// xᵢ = rᵢ yᵢ / (u + dᵢ) = nᵢ eᵢ / (u + dᵢ).
fn off_surface<const N: usize>(e: [f64; N], y: [f64; N], g: f64) -> [f64; N] {
    let last = e[N - 1];
    let z: [f64; N] = std::array::from_fn(|i| y[i] / e[i]);
    let r: [f64; N] = std::array::from_fn(|i| (e[i] / last).powi(2));
    let n: [f64; N] = std::array::from_fn(|i| r[i] * z[i]);
    let d: [f64; N] = std::array::from_fn(|i| (e[i] - last) * (e[i] + last) / (last * last));
    let mut u0 = z[N - 1];
    let mut u1 = if g < 0.0 { 1.0 } else { robust_length(&n) };
    let mut u = u0;
    for _ in 0..MAX_BISECTIONS {
        u = 0.5 * (u0 + u1);
        if u == u0 || u == u1 {
            break;
        }
        let f = (0..N).map(|i| (n[i] / (u + d[i])).powi(2)).sum::<f64>() - 1.0;
        if f > 0.0 {
            u0 = u;
        } else if f < 0.0 {
            u1 = u;
        } else {
            break;
        }
    }
    std::array::from_fn(|i| n[i] * e[i] / (u + d[i]))
}

/// ‖v‖ without overflow or underflow.
fn robust_length(v: &[f64]) -> f64 {
    let m = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if m == 0.0 {
        0.0
    } else {
        m * v.iter().map(|x| (x / m).powi(2)).sum::<f64>().sqrt()
    }
}
