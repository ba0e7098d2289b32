//! Synthetic ellipsoids and their point clouds (also used by `benches/ellipsoid_fit.rs`).
#![allow(dead_code)]

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::{Quat, Rot3, Vec3};
use rand::Rng;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

/// A reproducible RNG.
pub fn rng(seed: u64) -> Pcg64 {
    rand::SeedableRng::seed_from_u64(seed)
}

/// A standard normal 3-vector.
pub fn gaussian(rng: &mut Pcg64) -> Vec3 {
    Vec3::from_fn(|_, _| rng.sample::<f64, _>(StandardNormal))
}

/// A uniformly random unit vector.
pub fn unit(rng: &mut Pcg64) -> Vec3 {
    loop {
        if let Some(u) = gaussian(rng).try_normalize(1e-9) {
            return u;
        }
    }
}

/// A uniformly random rotation (normalised Gaussian quaternion).
pub fn rotation(rng: &mut Pcg64) -> Rot3 {
    let g = gaussian(rng);
    let w: f64 = rng.sample(StandardNormal);
    let q = Quat::from_quaternion(aviary_interfaces::nalgebra::Quaternion::new(
        w, g.x, g.y, g.z,
    ));
    q.to_rotation_matrix()
}

/// An ellipsoid with centre in [−5, 5]³ m, semi-axes in [`min_axis`, `max_axis`] m and a
/// random orientation.
pub fn random_ellipsoid(rng: &mut Pcg64, min_axis: f64, max_axis: f64) -> Ellipsoid {
    let center = Vec3::from_fn(|_, _| rng.random_range(-5.0..5.0));
    let semi_axes = Vec3::from_fn(|_, _| rng.random_range(min_axis..max_axis));
    Ellipsoid::new(center, semi_axes, rotation(rng)).expect("valid by construction")
}

/// Surface point of `e` in the direction `u` of its unit-sphere parametrisation.
pub fn surface_point(e: &Ellipsoid, u: &Vec3) -> Vec3 {
    e.to_world(&u.component_mul(&e.semi_axes))
}

/// `n` surface points (uniform directions in the normalised frame), each displaced by
/// isotropic Gaussian noise of standard deviation `sigma` [m] per axis.
pub fn surface_points(e: &Ellipsoid, n: usize, sigma: f64, rng: &mut Pcg64) -> Vec<Vec3> {
    (0..n)
        .map(|_| {
            let u = unit(rng);
            surface_point(e, &u) + gaussian(rng) * sigma
        })
        .collect()
}

/// The surface points whose outward normal faces `camera` (the side a camera there sees,
/// ignoring the field of view).
pub fn visible_points(e: &Ellipsoid, n: usize, camera: &Vec3, rng: &mut Pcg64) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let p = surface_point(e, &unit(rng));
        if e.gradient(&p).dot(&(camera - p)) > 0.0 {
            out.push(p);
        }
    }
    out
}

/// A `w × h` pinhole depth frame of `e` from `camera` looking at its centre, the field
/// of view shrunk until every ray hits (so the frame holds `w · h` points of the
/// visible side), plus Gaussian range noise `sigma` [m] along each ray.
pub fn depth_frame(
    e: &Ellipsoid,
    camera: &Vec3,
    w: usize,
    h: usize,
    sigma: f64,
    rng: &mut Pcg64,
) -> Vec<Vec3> {
    let forward = (e.center - camera).normalize();
    let left = Vec3::z()
        .cross(&forward)
        .try_normalize(1e-6)
        .unwrap_or_else(Vec3::y);
    let up = forward.cross(&left);
    let mut half = 1.0_f64; // tan of the half field of view (horizontal)
    loop {
        let mut frame = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                let x = half * (2.0 * (i as f64 + 0.5) / w as f64 - 1.0);
                let y = half * (h as f64 / w as f64) * (2.0 * (j as f64 + 0.5) / h as f64 - 1.0);
                let dir = (forward + left * x + up * y).normalize();
                if let Some((t0, _)) = e.ray_interval(camera, &dir) {
                    if t0 > 0.0 {
                        let noise: f64 = rng.sample(StandardNormal);
                        frame.push(camera + dir * (t0 + sigma * noise));
                    }
                }
            }
        }
        if frame.len() == w * h {
            return frame;
        }
        half *= 0.97;
    }
}
