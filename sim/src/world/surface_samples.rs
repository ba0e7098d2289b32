//! Surface samples of every obstacle kind at about a given spacing s [m], for the
//! abstract sensor ([`super::AbstractSensor`]).
//!
//! - sphere: a Fibonacci (golden-angle spiral) lattice, even in area (Á. González,
//!   "Measurement of Areas on a Sphere Using Fibonacci and Latitude–Longitude
//!   Lattices", Mathematical Geosciences, 2010), with as many points as a hexagonal
//!   lattice of spacing s needs for the area: N = ⌈A / (√3/2 · s²)⌉;
//! - ellipsoid: the same lattice mapped from the unit sphere by diag(a, b, c) is
//!   denser where the surface is less stretched (by up to the axis ratio k), so it is
//!   taken k-fold denser (4k, at most 64-fold) and thinned greedily, in lattice order,
//!   to a [`THIN`]·s separation (a maximal separated set: no two samples closer, no
//!   surface point much farther from one);
//! - yawed box: each face a grid of ⌈2h/s⌉ cells per side, one sample per cell centre;
//! - z-cylinder: rings of ⌈2πr/s⌉ on the side (staggered), ⌈2h/s⌉ rows; on each cap
//!   concentric rings ⌈r/s⌉ deep;
//! - mesh: per triangle, rows parallel to its longest edge, ⌈height/s⌉ of them, each
//!   cut into pieces of at most s, one sample per piece centre.
//!
//! Every sample lies on the surface to rounding (for the ellipsoid, ‖S⁻¹q‖ = 1 to a
//! few ulps). [`count`] bounds the number [`sample`] pushes without generating them.

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::Vec3;

use super::obstacle::ObstacleShape;

/// Area per point of a hexagonal lattice of unit spacing (√3/2).
const HEX: f64 = 0.866_025_403_784_438_6;
/// Separation of thinned ellipsoid samples, in units of the spacing: the maximal
/// separated set then has the nearest-neighbour distances of the sphere's lattice
/// (mean ≈ 0.88 s, measured).
pub(crate) const THIN: f64 = 0.85;
/// Largest oversampling of an ellipsoid's candidate lattice before thinning.
const MAX_OVERSAMPLE: f64 = 64.0;

/// An upper bound of the number of samples [`sample`] pushes for `shape` at `spacing`
/// [m] (f64: it may be astronomically large for a tiny spacing). For an ellipsoid it is
/// the disk-packing bound of its thinned samples, A / (π (THIN·s/2)²), up to the
/// curvature and the ~1 % of the area formula.
pub(crate) fn count(shape: &ObstacleShape, spacing: f64) -> f64 {
    let cells = |len: f64| (len / spacing).ceil().max(1.0);
    match shape {
        ObstacleShape::Sphere { radius, .. } => {
            fibonacci_count(4.0 * PI * radius * radius, spacing)
        }
        ObstacleShape::Ellipsoid { semi_axes, .. } => {
            let r = 0.5 * THIN * spacing;
            (ellipsoid_area(semi_axes) / (PI * r * r))
                .ceil()
                .max(fibonacci_count(ellipsoid_area(semi_axes), spacing))
        }
        ObstacleShape::Box {
            half_extents: h, ..
        } => {
            let (x, y, z) = (cells(2.0 * h.x), cells(2.0 * h.y), cells(2.0 * h.z));
            2.0 * (x * y + y * z + z * x)
        }
        ObstacleShape::Cylinder {
            radius,
            half_height,
            ..
        } => {
            let side = cells(TAU * radius) * cells(2.0 * half_height);
            // Ring k of a cap holds ⌈2π ρ_k / s⌉ ≤ 2π ρ_k / s + 1 samples.
            let rings = cells(*radius);
            let cap = TAU * radius / spacing * rings / 2.0 + rings + rings;
            side + 2.0 * cap
        }
        ObstacleShape::Mesh {
            vertices,
            triangles,
        } => triangles
            .iter()
            .map(|t| {
                let corners = t.map(|k| vertices[k as usize]);
                let (.., length, height) = longest_edge_frame(corners);
                cells(height) * (length / spacing + 1.0)
            })
            .sum(),
    }
}

/// Pushes `shape`'s surface samples [m], world, at about `spacing` [m] apart.
pub(crate) fn sample(shape: &ObstacleShape, spacing: f64, out: &mut Vec<Vec3>) {
    match shape {
        ObstacleShape::Sphere { center, radius } => {
            let n = fibonacci_count(4.0 * PI * radius * radius, spacing) as usize;
            out.extend((0..n).map(|i| center + fibonacci_point(i, n) * *radius));
        }
        ObstacleShape::Ellipsoid {
            center,
            semi_axes,
            rotation,
        } => {
            let e = Ellipsoid {
                center: *center,
                semi_axes: *semi_axes,
                rotation: *rotation,
            };
            sample_ellipsoid(&e, spacing, out);
        }
        ObstacleShape::Box {
            center,
            half_extents,
            yaw,
        } => sample_box(center, half_extents, *yaw, spacing, out),
        ObstacleShape::Cylinder {
            center,
            radius,
            half_height,
        } => sample_cylinder(center, *radius, *half_height, spacing, out),
        ObstacleShape::Mesh {
            vertices,
            triangles,
        } => {
            for t in triangles {
                sample_triangle(t.map(|k| vertices[k as usize]), spacing, out);
            }
        }
    }
}

/// Points a hexagonal lattice of spacing `spacing` needs for `area` (at least 1).
fn fibonacci_count(area: f64, spacing: f64) -> f64 {
    (area / (HEX * spacing * spacing)).ceil().max(1.0)
}

/// Point `i` of the `n`-point Fibonacci lattice on the unit sphere: z evenly spaced
/// (equal-area bands, Archimedes), longitude advanced by the golden angle.
fn fibonacci_point(i: usize, n: usize) -> Vec3 {
    let golden_angle = PI * (3.0 - 5f64.sqrt());
    let z = 1.0 - (2 * i + 1) as f64 / n as f64;
    let rho = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (golden_angle * i as f64).sin_cos();
    Vec3::new(rho * c, rho * s, z)
}

/// Surface area of an ellipsoid [m²] to about 1 % (K. Thomsen's approximation,
/// p = 1.6075): 4π ((aᵖbᵖ + aᵖcᵖ + bᵖcᵖ)/3)^{1/p}.
fn ellipsoid_area(s: &Vec3) -> f64 {
    let p = 1.6075;
    let (a, b, c) = (s.x.powf(p), s.y.powf(p), s.z.powf(p));
    4.0 * PI * ((a * b + a * c + b * c) / 3.0).powf(1.0 / p)
}

/// How much denser than the final samples an ellipsoid's candidate lattice is: 1 for a
/// sphere (no thinning), else 4·(longest / shortest semi-axis), at most 64.
fn oversample(s: &Vec3) -> f64 {
    let k = s.max() / s.min();
    if k <= 1.0 + 1e-9 {
        1.0
    } else {
        (4.0 * k).min(MAX_OVERSAMPLE)
    }
}

fn sample_ellipsoid(e: &Ellipsoid, spacing: f64, out: &mut Vec<Vec3>) {
    let m = oversample(&e.semi_axes);
    let n = (fibonacci_count(ellipsoid_area(&e.semi_axes), spacing) * m) as usize;
    let on_surface = |i: usize| e.to_world(&e.semi_axes.component_mul(&fibonacci_point(i, n)));
    if m == 1.0 {
        out.extend((0..n).map(on_surface));
        return;
    }
    // Greedy thinning on a hash grid of cell = separation: a candidate is kept when no
    // kept sample in the 27 cells around it is closer than the separation.
    let r = THIN * spacing;
    let key = |p: &Vec3| [0, 1, 2].map(|k| (p[k] / r).floor() as i64);
    let mut kept: HashMap<[i64; 3], Vec<Vec3>> = HashMap::new();
    for i in 0..n {
        let p = on_surface(i);
        let [x, y, z] = key(&p);
        let crowded = (-1..=1).any(|dx| {
            (-1..=1).any(|dy| {
                (-1..=1).any(|dz| {
                    kept.get(&[x + dx, y + dy, z + dz])
                        .is_some_and(|v| v.iter().any(|q| (q - p).norm_squared() < r * r))
                })
            })
        });
        if !crowded {
            kept.entry([x, y, z]).or_default().push(p);
            out.push(p);
        }
    }
}

/// Cell centres of `n` equal cells over [−h, h].
fn centres(h: f64, spacing: f64) -> impl Iterator<Item = f64> + Clone {
    let n = (2.0 * h / spacing).ceil().max(1.0) as usize;
    let step = 2.0 * h / n as f64;
    (0..n).map(move |i| -h + (i as f64 + 0.5) * step)
}

fn sample_box(center: &Vec3, h: &Vec3, yaw: f64, spacing: f64, out: &mut Vec<Vec3>) {
    let (s, c) = yaw.sin_cos();
    let to_world = |q: Vec3| center + Vec3::new(c * q.x - s * q.y, s * q.x + c * q.y, q.z);
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in [-1.0, 1.0] {
            for a in centres(h[u], spacing) {
                for b in centres(h[v], spacing) {
                    let mut q = Vec3::zeros();
                    q[axis] = side * h[axis];
                    q[u] = a;
                    q[v] = b;
                    out.push(to_world(q));
                }
            }
        }
    }
}

fn sample_cylinder(
    center: &Vec3,
    radius: f64,
    half_height: f64,
    spacing: f64,
    out: &mut Vec<Vec3>,
) {
    let around = (TAU * radius / spacing).ceil().max(1.0) as usize;
    for (row, z) in centres(half_height, spacing).enumerate() {
        let stagger = 0.5 * (row % 2) as f64;
        for j in 0..around {
            let (s, c) = (TAU * (j as f64 + stagger) / around as f64).sin_cos();
            out.push(center + Vec3::new(radius * c, radius * s, z));
        }
    }
    let rings = (radius / spacing).ceil().max(1.0) as usize;
    for z in [-half_height, half_height] {
        for k in 0..rings {
            let rho = radius * (k as f64 + 0.5) / rings as f64;
            let n = (TAU * rho / spacing).ceil().max(1.0) as usize;
            for j in 0..n {
                let (s, c) = (TAU * (j as f64 + 0.5 * (k % 2) as f64) / n as f64).sin_cos();
                out.push(center + Vec3::new(rho * c, rho * s, z));
            }
        }
    }
}

/// A triangle as its longest edge p0 → p1, the opposite vertex p2, the edge's length
/// and the triangle's height over it [m].
fn longest_edge_frame(v: [Vec3; 3]) -> (Vec3, Vec3, Vec3, f64, f64) {
    let k = (0..3)
        .max_by(|&i, &j| {
            let len = |k: usize| (v[(k + 1) % 3] - v[k]).norm_squared();
            len(i).total_cmp(&len(j))
        })
        .unwrap_or(0);
    let (p0, p1, p2) = (v[k], v[(k + 1) % 3], v[(k + 2) % 3]);
    let length = (p1 - p0).norm();
    let height = if length > 0.0 {
        (p1 - p0).cross(&(p2 - p0)).norm() / length
    } else {
        0.0
    };
    (p0, p1, p2, length, height)
}

fn sample_triangle(v: [Vec3; 3], spacing: f64, out: &mut Vec<Vec3>) {
    let (p0, p1, p2, length, height) = longest_edge_frame(v);
    let rows = (height / spacing).ceil().max(1.0) as usize;
    for k in 0..rows {
        // Row k at fraction t of the way from the edge to the opposite vertex.
        let t = (k as f64 + 0.5) / rows as f64;
        let (a, b) = (p0 + (p2 - p0) * t, p1 + (p2 - p1) * t);
        let n = (length * (1.0 - t) / spacing).ceil().max(1.0) as usize;
        out.extend((0..n).map(|j| a + (b - a) * ((j as f64 + 0.5) / n as f64)));
    }
}
