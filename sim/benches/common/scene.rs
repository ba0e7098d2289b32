//! The fixed depth-camera benchmark scene (issue 4 §3): ~200 analytic primitives
//! (spheres, yawed boxes, z-cylinders) scattered around a ~20k-triangle tunnel mesh, and
//! the camera poses it is seen from. Everything is generated from constants and one
//! seeded PCG stream, so every run casts the same rays at the same geometry.
//!
//! Layout, world ENU [m]:
//! - tunnel: an open tube (a shell) of 158 rings × 64 vertices (157 × 64 × 2 = 20 096
//!   triangles), radius ≈ 2.2 with a 3-lobed ±0.1 wobble, its centreline running from
//!   x = −15 to x = 15 with a gentle S-bend in y (±1.2) and z (2.5 ± 0.3);
//! - primitives: 67 spheres, 67 boxes, 66 cylinders, uniformly in x, y ∈ [−15, 15],
//!   z ∈ [−1, 6], kept out of the tube (and off its outer wall by 0.4 m) and at least
//!   1.5 m clear of every camera position;
//! - poses: `field` (among the primitives, looking across them at the tunnel wall),
//!   `tunnel` (inside the tube near one end, looking down its axis), `mouth` (outside,
//!   3.5 m before the entrance and off to one side: the tube's outside and inside,
//!   primitives beside and beyond it, and open sky).

use std::f64::consts::{PI, TAU};

use aviary_interfaces::math::{Pose, Quat, Vec3};
use aviary_sim::world::{ObstacleShape, World};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// Seed of the primitive layout.
pub const SEED: u64 = 0x0A71_A2B3;
/// Number of analytic primitives (a third each sphere, box, cylinder).
pub const PRIMITIVES: usize = 200;
/// Tunnel: vertices per ring.
pub const RING_VERTICES: usize = 64;
/// Tunnel: segments between rings (rings = segments + 1).
pub const SEGMENTS: usize = 157;
/// Tunnel: mean radius [m].
pub const TUNNEL_RADIUS: f64 = 2.2;
/// Tunnel: x of its two ends [m].
pub const TUNNEL_X: (f64, f64) = (-15.0, 15.0);

/// The benchmark scene: the obstacle lists (full, primitives only, tunnel only) and the
/// named camera poses (sensor → world; sensor x forward, z up).
pub struct Scene {
    pub primitives: Vec<ObstacleShape>,
    pub tunnel: ObstacleShape,
    pub poses: Vec<(&'static str, Pose)>,
}

impl Scene {
    /// Builds the scene (deterministic).
    pub fn new() -> Scene {
        let poses = poses();
        let positions: Vec<Vec3> = poses.iter().map(|(_, p)| p.translation.vector).collect();
        Scene {
            primitives: primitives(&positions),
            tunnel: tunnel(),
            poses,
        }
    }

    /// Primitives plus the tunnel.
    pub fn full(&self) -> World {
        let mut all = self.primitives.clone();
        all.push(self.tunnel.clone());
        World::new(all).expect("the benchmark scene is valid")
    }

    /// The primitives alone.
    pub fn primitives_only(&self) -> World {
        World::new(self.primitives.clone()).expect("the benchmark scene is valid")
    }

    /// The tunnel alone.
    pub fn tunnel_only(&self) -> World {
        World::new(vec![self.tunnel.clone()]).expect("the benchmark scene is valid")
    }

    /// Triangles in the tunnel mesh.
    pub fn tunnel_triangles(&self) -> usize {
        match &self.tunnel {
            ObstacleShape::Mesh { triangles, .. } => triangles.len(),
            _ => 0,
        }
    }
}

/// Tunnel centreline at parameter s ∈ [0, 1].
fn centreline(s: f64) -> Vec3 {
    let x = TUNNEL_X.0 + (TUNNEL_X.1 - TUNNEL_X.0) * s;
    Vec3::new(
        x,
        1.2 * (PI * s).sin() * (TAU * s).cos(),
        2.5 + 0.3 * (TAU * s).sin(),
    )
}

/// Unit tangent of the centreline (central difference).
fn tangent(s: f64) -> Vec3 {
    let h = 1e-4;
    (centreline(s + h) - centreline(s - h)).normalize()
}

/// Tube radius at parameter s and ring angle θ [rad].
fn radius(s: f64, theta: f64) -> f64 {
    TUNNEL_RADIUS + 0.1 * (3.0 * theta).sin() * (5.0 * PI * s).cos()
}

/// The tube: rings of `RING_VERTICES` around the centreline, quads split in two.
fn tunnel() -> ObstacleShape {
    tunnel_mesh(SEGMENTS, RING_VERTICES)
}

/// The same tube surface as [`tunnel`], tessellated `factor`× finer along and around
/// it (`factor²` × the triangles).
pub fn dense_tunnel(factor: usize) -> ObstacleShape {
    tunnel_mesh(SEGMENTS * factor, RING_VERTICES * factor)
}

/// The tube with `segments` segments of `ring_vertices` vertices per ring.
fn tunnel_mesh(segments: usize, ring_vertices: usize) -> ObstacleShape {
    let mut vertices = Vec::with_capacity((segments + 1) * ring_vertices);
    for i in 0..=segments {
        let s = i as f64 / segments as f64;
        let t = tangent(s);
        let u = Vec3::z().cross(&t).normalize(); // horizontal, across the tube
        let v = t.cross(&u); // mostly up
        for j in 0..ring_vertices {
            let theta = TAU * j as f64 / ring_vertices as f64;
            let r = radius(s, theta);
            vertices.push(centreline(s) + (u * theta.cos() + v * theta.sin()) * r);
        }
    }
    let n = ring_vertices as u32;
    let mut triangles = Vec::with_capacity(2 * segments * ring_vertices);
    for i in 0..segments as u32 {
        for j in 0..n {
            let a = i * n + j;
            let b = i * n + (j + 1) % n;
            let (c, d) = (a + n, b + n);
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    ObstacleShape::Mesh {
        vertices,
        triangles,
    }
}

/// Distance from `p` to the tube axis, measured in the plane x = p.x (the bend is
/// gentle enough for that to be close to the true distance).
fn axis_distance(p: &Vec3) -> f64 {
    let s = ((p.x - TUNNEL_X.0) / (TUNNEL_X.1 - TUNNEL_X.0)).clamp(0.0, 1.0);
    let c = centreline(s);
    if p.x < TUNNEL_X.0 || p.x > TUNNEL_X.1 {
        f64::INFINITY
    } else {
        (p.yz() - c.yz()).norm()
    }
}

/// `PRIMITIVES` spheres, boxes and cylinders, round robin, placed by rejection.
fn primitives(cameras: &[Vec3]) -> Vec<ObstacleShape> {
    let mut rng = Pcg64::seed_from_u64(SEED);
    let mut out = Vec::with_capacity(PRIMITIVES);
    while out.len() < PRIMITIVES {
        let center = Vec3::new(
            rng.random_range(-15.0..15.0),
            rng.random_range(-15.0..15.0),
            rng.random_range(-1.0..6.0),
        );
        let (shape, extent) = match out.len() % 3 {
            0 => {
                let radius = rng.random_range(0.2..0.8);
                (ObstacleShape::Sphere { center, radius }, radius)
            }
            1 => {
                let he = Vec3::new(
                    rng.random_range(0.2..0.8),
                    rng.random_range(0.2..0.8),
                    rng.random_range(0.2..0.8),
                );
                let yaw = rng.random_range(0.0..PI);
                let shape = ObstacleShape::Box {
                    center,
                    half_extents: he,
                    yaw,
                };
                (shape, he.norm())
            }
            _ => {
                let radius = rng.random_range(0.15..0.5);
                let half_height = rng.random_range(0.5..2.5);
                let shape = ObstacleShape::Cylinder {
                    center,
                    radius,
                    half_height,
                };
                (shape, (radius * radius + half_height * half_height).sqrt())
            }
        };
        let clear_of_tunnel = axis_distance(&center) > TUNNEL_RADIUS + 0.5 + extent;
        let clear_of_cameras = cameras.iter().all(|c| (c - center).norm() > 1.5 + extent);
        if clear_of_tunnel && clear_of_cameras {
            out.push(shape);
        }
    }
    out
}

/// Sensor → world pose at `position` looking along `yaw` [rad] (about z), pitched down
/// by `pitch_down` [rad].
fn look(position: Vec3, yaw: f64, pitch_down: f64) -> Pose {
    Pose::from_parts(
        position.into(),
        Quat::from_euler_angles(0.0, pitch_down, yaw),
    )
}

/// The named camera poses.
fn poses() -> Vec<(&'static str, Pose)> {
    let s = 0.1;
    let t = tangent(s);
    vec![
        ("field", look(Vec3::new(0.5, -9.0, 2.0), 0.5 * PI, 0.0)),
        ("tunnel", look(centreline(s), t.y.atan2(t.x), -t.z.asin())),
        ("mouth", look(Vec3::new(-18.5, -2.5, 2.8), 0.55, 0.05)),
    ]
}
