//! The object-order capture against the per-ray one: the clouds must be identical, bit
//! for bit, on random scenes, poses and cameras, including the awkward cases (camera
//! inside a solid, touching a triangle, huge triangles crossing the camera plane,
//! nearly 180° fields of view, single-pixel images).

use std::f64::consts::{PI, TAU};

use aviary_interfaces::math::{Pose, Quat, Rot3, Vec3};
use rand::Rng;
use rand_pcg::Pcg64;

use super::{cube_mesh, point_in, rng, tube_triangles, unit};
use crate::world::{DepthCamera, DepthCameraParams, ObstacleShape, World};

/// Both captures of `world` from `pose`, with the same noise stream; panics naming
/// the first differing point.
fn assert_same(cam: &DepthCamera, world: &World, pose: &Pose, what: &str) -> usize {
    let (mut fast, mut slow) = (Vec::new(), Vec::new());
    cam.capture(world, pose, &mut rng(5), &mut fast);
    cam.capture_rays(world, pose, &mut rng(5), &mut slow);
    let first_diff = fast
        .iter()
        .zip(&slow)
        .position(|(a, b)| a.map(f32::to_bits) != b.map(f32::to_bits));
    assert!(
        first_diff.is_none() && fast.len() == slow.len(),
        "{what}: object-order {} points, per-ray {}; first difference at point {:?}: {:?} vs {:?}",
        fast.len(),
        slow.len(),
        first_diff,
        first_diff.map(|i| fast[i]),
        first_diff.map(|i| slow[i]),
    );
    fast.len()
}

fn random_camera(rng: &mut Pcg64) -> DepthCamera {
    let fov = |rng: &mut Pcg64| {
        if rng.random_bool(0.2) {
            rng.random_range(2.8..3.13) // nearly 180°
        } else {
            rng.random_range(0.2..2.0)
        }
    };
    let params = DepthCameraParams {
        width: rng.random_range(1..48),
        height: rng.random_range(1..36),
        h_fov: fov(rng),
        v_fov: fov(rng),
        range_max: rng.random_range(2.0..30.0),
        range_min: rng.random_range(0.0..0.5),
        noise_std: if rng.random_bool(0.3) { 0.02 } else { 0.0 },
    };
    DepthCamera::new(params).expect("valid random camera")
}

fn random_pose(rng: &mut Pcg64, around: Vec3, h: f64) -> Pose {
    let axis = aviary_interfaces::math::nalgebra::Unit::new_normalize(unit(rng));
    Pose::from_parts(
        point_in(rng, around, h).into(),
        Quat::from_axis_angle(&axis, rng.random_range(0.0..TAU)),
    )
}

/// A wobbly open tube along x (a shell), `rings × n` vertices.
fn tube(c: Vec3, radius: f64, length: f64, rings: u32, n: u32) -> ObstacleShape {
    let vertices = (0..rings)
        .flat_map(|i| {
            (0..n).map(move |j| {
                let th = TAU * j as f64 / n as f64;
                let r = radius * (1.0 + 0.05 * (3.0 * th).sin());
                c + Vec3::new(
                    length * i as f64 / (rings - 1) as f64,
                    r * th.cos(),
                    r * th.sin(),
                )
            })
        })
        .collect();
    ObstacleShape::Mesh {
        vertices,
        triangles: tube_triangles(rings, n),
    }
}

/// A soup of `n` random triangles (an open mesh) in a cube of half-size `h`.
fn soup(rng: &mut Pcg64, c: Vec3, h: f64, n: u32, size: f64) -> ObstacleShape {
    let mut vertices = Vec::new();
    for _ in 0..n {
        let p = point_in(rng, c, h);
        vertices.extend([p, point_in(rng, p, size), point_in(rng, p, size)]);
    }
    ObstacleShape::Mesh {
        vertices,
        triangles: (0..n).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect(),
    }
}

fn random_primitive(rng: &mut Pcg64, c: Vec3, h: f64) -> ObstacleShape {
    let center = point_in(rng, c, h);
    match rng.random_range(0..5) {
        0 => ObstacleShape::Sphere {
            center,
            radius: rng.random_range(0.1..1.5),
        },
        1 => ObstacleShape::Box {
            center,
            half_extents: Vec3::new(
                rng.random_range(0.05..1.5),
                rng.random_range(0.05..1.5),
                rng.random_range(0.05..1.5),
            ),
            yaw: rng.random_range(0.0..PI),
        },
        2 => ObstacleShape::Cylinder {
            center,
            radius: rng.random_range(0.05..1.0),
            half_height: rng.random_range(0.1..2.0),
        },
        3 => cube_mesh(center, rng.random_range(0.1..1.0), rng.random_bool(0.5)),
        _ => random_ellipsoid(rng, center),
    }
}

/// An ellipsoid from needle to pancake, in any orientation.
fn random_ellipsoid(rng: &mut Pcg64, center: Vec3) -> ObstacleShape {
    ObstacleShape::Ellipsoid {
        center,
        semi_axes: Vec3::new(
            rng.random_range(0.02..2.0),
            rng.random_range(0.02..2.0),
            rng.random_range(0.02..2.0),
        ),
        rotation: Rot3::from_scaled_axis(unit(rng) * rng.random_range(0.0..PI)),
    }
}

#[test]
fn random_scenes_match_the_per_ray_capture() {
    let mut rng = rng(21);
    let mut points = 0;
    for scene in 0..12 {
        let mut obstacles: Vec<ObstacleShape> = (0..rng.random_range(0..40))
            .map(|_| random_primitive(&mut rng, Vec3::zeros(), 8.0))
            .collect();
        obstacles.push(tube(Vec3::new(-6.0, 0.5, 0.0), 2.0, 12.0, 40, 24));
        obstacles.push(soup(&mut rng, Vec3::new(2.0, -3.0, 1.0), 4.0, 600, 0.8));
        let world = World::new(obstacles).expect("valid random scene");
        for view in 0..25 {
            let cam = random_camera(&mut rng);
            // Every fifth pose inside the tube, looking along it.
            let pose = if view % 5 == 0 {
                Pose::from_parts(
                    point_in(&mut rng, Vec3::new(0.0, 0.5, 0.0), 1.0).into(),
                    Quat::from_euler_angles(
                        rng.random_range(-0.3..0.3),
                        rng.random_range(-0.3..0.3),
                        rng.random_range(-PI..PI),
                    ),
                )
            } else {
                random_pose(&mut rng, Vec3::zeros(), 10.0)
            };
            points += assert_same(&cam, &world, &pose, &format!("scene {scene} view {view}"));
        }
    }
    assert!(
        points > 20_000,
        "only {points} points: the scenes are too empty"
    );
}

#[test]
fn awkward_cases_match_the_per_ray_capture() {
    let mut rng = rng(22);
    let cam = DepthCamera::new(DepthCameraParams {
        width: 40,
        height: 30,
        noise_std: 0.0,
        ..DepthCameraParams::default()
    })
    .expect("valid");
    let wide = DepthCamera::new(DepthCameraParams {
        width: 31,
        height: 17,
        h_fov: 3.1,
        v_fov: 3.0,
        ..DepthCameraParams::default()
    })
    .expect("valid");
    // A huge triangle whose plane passes near the camera, and one crossing the camera
    // plane at a grazing angle.
    let big = ObstacleShape::Mesh {
        vertices: vec![
            Vec3::new(-500.0, -500.0, 0.3),
            Vec3::new(500.0, -500.0, 0.3),
            Vec3::new(0.0, 800.0, 0.3),
            Vec3::new(-2.0, 0.0, -1.0),
            Vec3::new(5.0, 0.0004, 0.0),
            Vec3::new(5.0, -0.0004, 2.0),
        ],
        triangles: vec![[0, 1, 2], [3, 4, 5]],
    };
    let solid = cube_mesh(Vec3::new(0.0, 0.0, 0.0), 0.5, false);
    let world = World::new(vec![
        big,
        solid,
        ObstacleShape::Sphere {
            center: Vec3::new(3.0, 0.0, 0.0),
            radius: 0.5,
        },
        tube(Vec3::new(-3.0, 0.0, 0.0), 1.5, 6.0, 30, 20),
        // A tilted pancake ellipsoid whose plane passes near the camera positions,
        // and a needle.
        ObstacleShape::Ellipsoid {
            center: Vec3::new(0.0, -3.0, 0.0),
            semi_axes: Vec3::new(6.0, 4.0, 0.01),
            rotation: Rot3::from_euler_angles(0.05, -0.02, 0.3),
        },
        ObstacleShape::Ellipsoid {
            center: Vec3::new(1.5, 1.5, 1.5),
            semi_axes: Vec3::new(0.02, 0.03, 3.0),
            rotation: Rot3::from_euler_angles(0.7, 0.2, 0.0),
        },
    ])
    .expect("valid");
    let mut poses = vec![
        // Inside the solid cube.
        Pose::identity(),
        // On the cube's face, looking out and looking in.
        Pose::from_parts(Vec3::new(0.5, 0.0, 0.0).into(), Quat::identity()),
        Pose::from_parts(
            Vec3::new(0.5, 0.0, 0.0).into(),
            Quat::from_euler_angles(0.0, 0.0, PI),
        ),
        // 0.3 mm below the huge triangle, looking along it; then exactly in its plane.
        Pose::from_parts(Vec3::new(1.0, 2.0, 0.2997).into(), Quat::identity()),
        Pose::from_parts(Vec3::new(1.0, 2.0, 0.3).into(), Quat::identity()),
        // Within the near guard of the sphere, and inside it.
        Pose::from_parts(Vec3::new(2.4996, 0.0, 0.0).into(), Quat::identity()),
        Pose::from_parts(Vec3::new(3.1, 0.0, 0.0).into(), Quat::identity()),
        // Inside the pancake, on its surface, and just outside its rim.
        Pose::from_parts(Vec3::new(0.0, -3.0, 0.0).into(), Quat::identity()),
        Pose::from_parts(
            Vec3::new(0.0, -3.0, 0.01).into(),
            Quat::from_euler_angles(0.0, 0.0, 0.0),
        ),
        Pose::from_parts(
            (Vec3::new(0.0, -3.0, 0.0)
                + Rot3::from_euler_angles(0.05, -0.02, 0.3) * Vec3::new(6.0005, 0.0, 0.0))
            .into(),
            Quat::from_euler_angles(0.0, 0.0, PI),
        ),
        // On the tube wall.
        Pose::from_parts(
            Vec3::new(-1.0, 1.5, 0.0).into(),
            Quat::from_euler_angles(0.0, 0.0, -0.5),
        ),
    ];
    for _ in 0..60 {
        poses.push(random_pose(&mut rng, Vec3::new(0.0, 0.0, 0.3), 3.0));
    }
    for (n, pose) in poses.iter().enumerate() {
        assert_same(&cam, &world, pose, &format!("pose {n}"));
        assert_same(&wide, &world, pose, &format!("wide, pose {n}"));
    }
    // Nothing at all, and everything out of range.
    let empty = World::new(vec![]).expect("valid");
    assert_eq!(assert_same(&cam, &empty, &Pose::identity(), "empty"), 0);
    let far = Pose::from_parts(Vec3::new(0.0, 0.0, 900.0).into(), Quat::identity());
    assert_eq!(assert_same(&cam, &world, &far, "far"), 0);
}
