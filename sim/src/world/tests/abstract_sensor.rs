//! The abstract sensor against brute force and the world's exact queries: what it
//! returns is on a surface and in range, nothing in range is left out, the nearest
//! distance is exact, and the samples cover every surface at about the spacing.

use aviary_interfaces::math::{Rot3, Vec3};
use rand::Rng;
use rand_pcg::Pcg64;

use super::{cube_mesh, point_in, rng, tube_triangles, unit};
use crate::world::surface_samples::{self, THIN};
use crate::world::{
    AbstractSensor, AbstractSensorError, AbstractSensorParams, ObstacleShape, World,
};

/// Five ch4-sized ellipsoids (semi-axes 2–7 m) and one of every other kind.
fn mixed_world() -> World {
    let ellipsoid = |c: [f64; 3], s: [f64; 3], rpy: [f64; 3]| ObstacleShape::Ellipsoid {
        center: Vec3::from(c),
        semi_axes: Vec3::from(s),
        rotation: Rot3::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    };
    let ring = 24u32;
    let tube = ObstacleShape::Mesh {
        vertices: (0..10u32)
            .flat_map(|i| {
                (0..ring).map(move |j| {
                    let th = std::f64::consts::TAU * f64::from(j) / f64::from(ring);
                    Vec3::new(-30.0 + 2.0 * f64::from(i), 2.0 * th.cos(), 2.0 * th.sin())
                })
            })
            .collect(),
        triangles: tube_triangles(10, ring),
    };
    World::new(vec![
        ellipsoid([5.0, 3.0, -3.0], [5.0, 7.0, 2.0], [0.0, 0.0, 0.0]),
        ellipsoid([20.0, 5.0, 4.0], [3.0, 2.0, 6.0], [0.3, 0.2, 0.1]),
        ellipsoid([0.0, 22.0, 8.0], [6.0, 4.0, 3.0], [0.0, 0.9, 0.4]),
        ellipsoid([-12.0, 14.0, 2.0], [2.0, 2.0, 2.0], [0.0, 0.0, 0.0]),
        ellipsoid([12.0, 30.0, 12.0], [7.0, 3.5, 2.5], [1.0, -0.4, 2.0]),
        ObstacleShape::Sphere {
            center: Vec3::new(-10.0, -10.0, 0.0),
            radius: 1.5,
        },
        ObstacleShape::Box {
            center: Vec3::new(-20.0, 5.0, 0.0),
            half_extents: Vec3::new(2.0, 0.7, 1.2),
            yaw: 0.6,
        },
        ObstacleShape::Cylinder {
            center: Vec3::new(25.0, -10.0, 0.0),
            radius: 1.1,
            half_height: 3.0,
        },
        cube_mesh(Vec3::new(30.0, 20.0, 0.0), 1.5, false),
        tube,
    ])
    .expect("valid")
}

fn sensor(world: &World) -> AbstractSensor {
    AbstractSensor::new(world, AbstractSensorParams::default()).expect("valid params")
}

/// Query positions: near surfaces (within range of something), inside solids, and far.
fn positions(world: &World, rng: &mut Pcg64, n: usize) -> Vec<Vec3> {
    let samples = sensor(world).samples().to_vec();
    (0..n)
        .map(|i| match i % 3 {
            0 => {
                samples[rng.random_range(0..samples.len())] + unit(rng) * rng.random_range(0.0..6.0)
            }
            1 => point_in(rng, Vec3::new(0.0, 10.0, 0.0), 35.0),
            _ => {
                anchor(&world.obstacles()[i % world.obstacles().len()])
                    + unit(rng) * rng.random_range(0.0..1.0)
            }
        })
        .collect()
}

/// A point of or in `shape` [m]: its centre, or a mesh's first vertex.
fn anchor(shape: &ObstacleShape) -> Vec3 {
    match shape {
        ObstacleShape::Sphere { center, .. }
        | ObstacleShape::Box { center, .. }
        | ObstacleShape::Cylinder { center, .. }
        | ObstacleShape::Ellipsoid { center, .. } => *center,
        ObstacleShape::Mesh { vertices, .. } => vertices[0],
    }
}

#[test]
fn returned_points_are_in_range_and_on_a_surface() {
    let world = mixed_world();
    let sensor = sensor(&world);
    let range = sensor.params().range;
    let mut rng = rng(41);
    let mut out = Vec::new();
    let mut seen = 0;
    for p in positions(&world, &mut rng, 300) {
        let exact = sensor.query(p, &mut out);
        assert!(exact <= out.len());
        seen += out.len();
        for x in &out {
            assert!(
                (x - p).norm() <= range * (1.0 + 1e-12),
                "{p:?}: {x:?} out of range"
            );
            let on = world.nearest(*x).expect("non-empty").distance;
            assert!(on.abs() < 1e-9, "{p:?}: {x:?} is {on} m off every surface");
        }
    }
    assert!(
        seen > 100_000,
        "only {seen} points: the queries see too little"
    );
}

#[test]
fn nearest_returned_point_is_the_exact_nearest() {
    let world = mixed_world();
    let sensor = sensor(&world);
    let mut rng = rng(42);
    let mut out = Vec::new();
    let mut within = 0;
    for p in positions(&world, &mut rng, 600) {
        let exact = sensor.query(p, &mut out);
        let n = world.nearest(p).expect("non-empty");
        let best = out
            .iter()
            .map(|x| (x - p).norm())
            .fold(f64::INFINITY, f64::min);
        if n.distance <= sensor.params().range {
            within += 1;
            // The solids do not overlap, so the deepest penetration is the nearest.
            assert!(
                (best - n.distance.abs()).abs() < 1e-9,
                "{p:?}: {best} vs {n:?}"
            );
            assert!(out[..exact].iter().any(|x| (x - n.point).norm() < 1e-9));
        } else {
            assert!(
                out.is_empty(),
                "{p:?}: nothing within range, got {}",
                out.len()
            );
        }
    }
    assert!(within > 300, "only {within} positions within range");
}

#[test]
fn every_sample_within_range_is_returned() {
    let world = mixed_world();
    let sensor = sensor(&world);
    let range = sensor.params().range;
    let mut rng = rng(43);
    let mut out = Vec::new();
    for p in positions(&world, &mut rng, 150) {
        let exact = sensor.query(p, &mut out);
        let mut got: Vec<[u64; 3]> = out[exact..]
            .iter()
            .map(|x| x.map(f64::to_bits).into())
            .collect();
        let mut brute: Vec<[u64; 3]> = sensor
            .samples()
            .iter()
            .filter(|s| (*s - p).norm_squared() <= range * range)
            .map(|x| x.map(f64::to_bits).into())
            .collect();
        got.sort_unstable();
        brute.sort_unstable();
        assert_eq!(got, brute, "{p:?}");
        // The exact part: one point per obstacle within range, as the world lists them.
        let mut listed = Vec::new();
        world.obstacles_within(p, range, &mut listed);
        assert_eq!(exact, listed.len());
    }
}

#[test]
fn nothing_is_sensed_out_of_range() {
    let world = mixed_world();
    let sensor = sensor(&world);
    let mut out = vec![Vec3::zeros()];
    assert_eq!(sensor.query(Vec3::new(0.0, 0.0, 500.0), &mut out), 0);
    assert!(out.is_empty(), "the buffer is replaced");
    assert_eq!(sensor.query(Vec3::new(f64::NAN, 0.0, 0.0), &mut out), 0);
    assert!(out.is_empty());
    // Just beyond the range of the sphere's surface, and just within it.
    let range = sensor.params().range;
    let top = Vec3::new(-10.0, -10.0, 1.5);
    sensor.query(top + Vec3::z() * (range + 1e-6), &mut out);
    assert!(out.is_empty());
    assert_eq!(sensor.query(top + Vec3::z() * (range - 1e-6), &mut out), 1);
    let empty = World::new(Vec::new()).expect("valid");
    let blind = AbstractSensor::new(&empty, AbstractSensorParams::default()).expect("valid");
    assert_eq!(blind.query(Vec3::zeros(), &mut out), 0);
    assert!(out.is_empty() && blind.samples().is_empty());
}

/// Largest distance from random surface points of `shape` (by the world's nearest
/// point of random points near it) to the nearest sample.
fn covering_radius(shape: ObstacleShape, spacing: f64, rng: &mut Pcg64) -> (f64, usize) {
    let world = World::new(vec![shape.clone()]).expect("valid");
    let sensor = AbstractSensor::new(
        &world,
        AbstractSensorParams {
            range: 3.0,
            spacing,
        },
    )
    .expect("valid");
    let c = anchor(&shape);
    let mut worst: f64 = 0.0;
    for _ in 0..3000 {
        let on = world.nearest(point_in(rng, c, 8.0)).expect("one").point;
        let d = sensor
            .samples()
            .iter()
            .map(|s| (s - on).norm())
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(d);
    }
    (worst, sensor.samples().len())
}

#[test]
fn samples_cover_every_kind_of_surface_at_about_the_spacing() {
    let mut rng = rng(44);
    let s = 0.25;
    let shapes = [
        ObstacleShape::Sphere {
            center: Vec3::zeros(),
            radius: 2.0,
        },
        ObstacleShape::Ellipsoid {
            center: Vec3::zeros(),
            semi_axes: Vec3::new(5.0, 7.0, 2.0),
            rotation: Rot3::from_euler_angles(0.2, 0.3, 0.4),
        },
        ObstacleShape::Ellipsoid {
            center: Vec3::zeros(),
            semi_axes: Vec3::new(0.3, 3.0, 3.0),
            rotation: Rot3::identity(),
        },
        ObstacleShape::Box {
            center: Vec3::zeros(),
            half_extents: Vec3::new(2.0, 0.3, 1.1),
            yaw: 0.7,
        },
        ObstacleShape::Cylinder {
            center: Vec3::zeros(),
            radius: 1.3,
            half_height: 2.0,
        },
        cube_mesh(Vec3::zeros(), 1.7, true),
    ];
    for shape in shapes {
        let (worst, n) = covering_radius(shape.clone(), s, &mut rng);
        // The bound the sample cap is checked against holds.
        assert!(surface_samples::count(&shape, s) >= n as f64, "{shape:?}");
        assert!(
            worst <= 1.2 * s,
            "{shape:?}: a surface point {worst} m from every sample"
        );
        assert!(n > 10, "{shape:?}: {n} samples");
    }
}

#[test]
fn ellipsoid_samples_are_thinned_to_an_even_density() {
    // Needle-to-pancake ratios: the mapped lattice alone would crowd up to 10×.
    let e = ObstacleShape::Ellipsoid {
        center: Vec3::zeros(),
        semi_axes: Vec3::new(7.0, 2.0, 0.7),
        rotation: Rot3::from_euler_angles(0.5, 0.1, -0.3),
    };
    let world = World::new(vec![e]).expect("valid");
    let spacing = 0.25;
    let sensor = AbstractSensor::new(
        &world,
        AbstractSensorParams {
            range: 2.0,
            spacing,
        },
    )
    .expect("valid");
    let samples = sensor.samples();
    let mut out = Vec::new();
    let mut nearest_neighbour = 0.0;
    for (i, p) in samples.iter().enumerate().step_by(97) {
        let exact = sensor.query(*p, &mut out);
        let d = out[exact..]
            .iter()
            .filter(|q| *q != p)
            .map(|q| (q - p).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            d >= THIN * spacing * (1.0 - 1e-9),
            "sample {i}: neighbour at {d}"
        );
        nearest_neighbour += d;
    }
    let mean = nearest_neighbour / samples.len().div_ceil(97) as f64;
    assert!(
        (0.8 * spacing..1.3 * spacing).contains(&mean),
        "mean nearest-neighbour distance {mean}"
    );
}

#[test]
fn bad_params_are_refused_naming_the_field() {
    let world = mixed_world();
    let field = |params| match AbstractSensor::new(&world, params) {
        Err(AbstractSensorError::NotPositive { field, .. }) => field,
        Err(AbstractSensorError::TooManySamples { .. }) => "too many",
        Ok(_) => "ok",
    };
    let ok = AbstractSensorParams::default();
    assert_eq!(field(ok), "ok");
    assert_eq!(field(AbstractSensorParams { range: 0.0, ..ok }), "range");
    assert_eq!(
        field(AbstractSensorParams {
            range: f64::INFINITY,
            ..ok
        }),
        "range"
    );
    assert_eq!(
        field(AbstractSensorParams {
            spacing: -1.0,
            ..ok
        }),
        "spacing"
    );
    assert_eq!(
        field(AbstractSensorParams {
            spacing: f64::NAN,
            ..ok
        }),
        "spacing"
    );
    assert_eq!(
        field(AbstractSensorParams {
            spacing: 1e-6,
            ..ok
        }),
        "too many"
    );
    let text = AbstractSensor::new(
        &world,
        AbstractSensorParams {
            spacing: 1e-6,
            ..ok
        },
    )
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(text.contains("spacing"), "{text}");
}
