//! Tests of the world queries and the depth camera, against analytic answers and
//! parry's generic queries.

mod abstract_sensor;
mod camera;
mod camera_render;
mod ellipsoids;
mod queries;
mod range_sensors;
mod rays;
mod validation;

use aviary_interfaces::math::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use super::ObstacleShape;

pub(super) fn rng(seed: u64) -> Pcg64 {
    Pcg64::seed_from_u64(seed)
}

/// Uniform point in the box [-h, h]³ around `c`.
pub(super) fn point_in(rng: &mut Pcg64, c: Vec3, h: f64) -> Vec3 {
    c + Vec3::new(
        rng.random_range(-h..h),
        rng.random_range(-h..h),
        rng.random_range(-h..h),
    )
}

/// Uniform unit vector.
pub(super) fn unit(rng: &mut Pcg64) -> Vec3 {
    loop {
        let v = point_in(rng, Vec3::zeros(), 1.0);
        let n = v.norm();
        if n > 0.1 && n <= 1.0 {
            return v / n;
        }
    }
}

/// Analytic signed distance to a box yawed about z.
pub(super) fn box_sdf(p: Vec3, center: Vec3, he: Vec3, yaw: f64) -> f64 {
    let r = p - center;
    let (s, c) = yaw.sin_cos();
    let q = Vec3::new(c * r.x + s * r.y, -s * r.x + c * r.y, r.z);
    let d = q.abs() - he;
    d.sup(&Vec3::zeros()).norm() + d.max().min(0.0)
}

/// Analytic signed distance to a capped z-axis cylinder.
pub(super) fn cylinder_sdf(p: Vec3, center: Vec3, radius: f64, half_height: f64) -> f64 {
    let r = p - center;
    let dr = r.xy().norm() - radius;
    let dz = r.z.abs() - half_height;
    (dr.max(0.0).powi(2) + dz.max(0.0).powi(2)).sqrt() + dr.max(dz).min(0.0)
}

/// Axis-aligned closed cube mesh, 12 triangles wound outward (or inward if `flip`).
pub(super) fn cube_mesh(center: Vec3, half: f64, flip: bool) -> ObstacleShape {
    let vertices: Vec<Vec3> = (0..8u32)
        .map(|i| {
            let s = |bit: u32| if i & bit != 0 { half } else { -half };
            center + Vec3::new(s(1), s(2), s(4))
        })
        .collect();
    let mut triangles = Vec::new();
    for axis in 0..3 {
        for side in [0u32, 1] {
            let bit = 1u32 << axis;
            let (b1, b2) = (1u32 << ((axis + 1) % 3), 1u32 << ((axis + 2) % 3));
            let base = if side == 1 { bit } else { 0 };
            let quad = [base, base | b1, base | b1 | b2, base | b2];
            let mut outward = Vec3::zeros();
            outward[axis] = if side == 1 { 1.0 } else { -1.0 };
            for tri in [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]] {
                let [a, b, c] = tri.map(|k| vertices[k as usize]);
                let n = (b - a).cross(&(c - a));
                let mut tri = tri;
                if (n.dot(&outward) < 0.0) != flip {
                    tri.swap(1, 2);
                }
                triangles.push(tri);
            }
        }
    }
    ObstacleShape::Mesh {
        vertices,
        triangles,
    }
}

/// Triangles of a closed-around, open-ended tube of `rings` rings of `n` vertices each
/// (vertex j of ring i at index i·n + j), every quad split in two.
pub(super) fn tube_triangles(rings: u32, n: u32) -> Vec<[u32; 3]> {
    let mut triangles = Vec::with_capacity(2 * (rings.saturating_sub(1) * n) as usize);
    for i in 0..rings.saturating_sub(1) {
        for j in 0..n {
            let (a, b) = (i * n + j, i * n + (j + 1) % n);
            triangles.push([a, b, b + n]);
            triangles.push([a, b + n, a + n]);
        }
    }
    triangles
}
