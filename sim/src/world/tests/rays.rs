//! Ray casting: closed forms against parry, the BVH against brute force, and the
//! semantics of rays starting inside a shape.

use aviary_interfaces::math::{Point3, Pose, Quat, Rot3, Vec3};
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::{Ball, Cuboid, Cylinder, TriMesh};

use super::{cube_mesh, point_in, rng, unit};
use crate::world::primitive::{cylinder_pose, Primitive};
use crate::world::ray::{self, PreparedRay};
use crate::world::{ObstacleShape, World};

const RAYS: usize = 20_000;

/// Casts `RAYS` random rays with both functions; they must agree on hit/miss (except
/// grazing rays, whose chord is shorter than 1e-6 m) and on the distance.
fn agree(
    seed: u64,
    center: Vec3,
    spread: f64,
    ours: impl Fn(&PreparedRay) -> Option<f64>,
    parry: impl Fn(&Ray) -> Option<f64>,
    tol: f64,
) -> usize {
    let mut rng = rng(seed);
    let mut hits = 0;
    for _ in 0..RAYS {
        let o = point_in(&mut rng, center, spread);
        // Aim roughly at the shape so that about half the rays hit.
        let d = (center + point_in(&mut rng, Vec3::zeros(), 1.5) - o).normalize();
        let a = ours(&PreparedRay::new(o, d));
        let b = parry(&Ray::new(o.into(), d));
        match (a, b) {
            (Some(ta), Some(tb)) => {
                hits += 1;
                assert!((ta - tb).abs() < tol, "o {o:?} d {d:?}: {ta} vs parry {tb}");
            }
            (None, None) => {}
            (Some(t), None) | (None, Some(t)) => {
                // Grazing: the ray barely touches; stepping on must leave the shape.
                let exit = ours(&PreparedRay::new(o + d * (t + 1e-6), d));
                assert!(
                    exit != Some(0.0),
                    "o {o:?} d {d:?}: ours {a:?} vs parry {b:?}"
                );
            }
        }
    }
    hits
}

#[test]
fn cylinder_closed_form_agrees_with_parry() {
    let c = Vec3::new(1.0, 2.0, -0.5);
    let (r, h) = (0.7, 1.3);
    let pose = cylinder_pose(&c);
    let cyl = Cylinder::new(h, r);
    let hits = agree(
        1,
        c,
        4.0,
        |ray| ray::z_cylinder(ray, &c, r, h, 100.0),
        |ray| cyl.cast_ray(&pose, ray, 100.0, true),
        1e-6,
    );
    assert!(hits > RAYS / 5, "only {hits} hits");
}

#[test]
fn sphere_and_box_closed_forms_agree_with_parry() {
    let c = Vec3::new(-1.0, 0.5, 2.0);
    let ball = Ball::new(1.2);
    let pose = Pose::translation(c.x, c.y, c.z);
    let hits = agree(
        2,
        c,
        4.0,
        |ray| ray::sphere(ray, &c, 1.2, 100.0),
        |ray| ball.cast_ray(&pose, ray, 100.0, true),
        1e-9,
    );
    assert!(hits > RAYS / 5, "only {hits} sphere hits");

    let he = Vec3::new(1.5, 0.4, 0.9);
    let yaw: f64 = -0.9;
    let cuboid = Cuboid::new(he);
    let pose = Pose::from_parts(c.into(), Quat::from_axis_angle(&Vec3::z_axis(), yaw));
    let hits = agree(
        3,
        c,
        4.0,
        |ray| ray::yawed_box(ray, &c, &he, yaw.cos(), yaw.sin(), 100.0),
        |ray| cuboid.cast_ray(&pose, ray, 100.0, true),
        1e-9,
    );
    assert!(hits > RAYS / 5, "only {hits} box hits");
}

#[test]
fn mesh_ray_agrees_with_parry_trimesh() {
    let c = Vec3::new(0.5, -1.0, 1.0);
    let shape = cube_mesh(c, 1.0, false);
    let ObstacleShape::Mesh {
        vertices,
        triangles,
    } = &shape
    else {
        unreachable!("cube_mesh builds a mesh")
    };
    let points = vertices.iter().map(|v| Point3::from(*v)).collect();
    let parry_mesh = TriMesh::new(points, triangles.clone()).expect("valid mesh");
    let prim = Primitive::new(&shape).expect("valid mesh");
    let mut rng = rng(4);
    for _ in 0..RAYS {
        // Origins outside the cube only: parry's mesh has no inside.
        let o = point_in(&mut rng, c, 4.0);
        if (o - c).amax() <= 1.0 {
            continue;
        }
        let d = unit(&mut rng);
        let a = prim.cast_ray(&PreparedRay::new(o, d), 100.0);
        let b = parry_mesh.cast_local_ray(&Ray::new(o.into(), d), 100.0, true);
        match (a, b) {
            (Some(ta), Some(tb)) => assert!((ta - tb).abs() < 1e-9, "{ta} vs {tb}"),
            (None, None) => {}
            _ => panic!("o {o:?} d {d:?}: ours {a:?} vs parry {b:?}"),
        }
    }
}

#[test]
fn bvh_ray_cast_matches_brute_force() {
    // A random field of 60 mixed obstacles.
    let mut rng = rng(5);
    let mut shapes = Vec::new();
    for k in 0..60 {
        let center = point_in(&mut rng, Vec3::zeros(), 10.0);
        shapes.push(match k % 5 {
            0 => ObstacleShape::Sphere {
                center,
                radius: 0.5 + (k as f64) * 0.02,
            },
            4 => ObstacleShape::Ellipsoid {
                center,
                semi_axes: Vec3::new(1.2, 0.3, 0.7),
                rotation: Rot3::from_euler_angles(k as f64, 0.5 * k as f64, 0.2 * k as f64),
            },
            1 => ObstacleShape::Box {
                center,
                half_extents: Vec3::new(1.0, 0.3, 0.6),
                yaw: k as f64,
            },
            2 => ObstacleShape::Cylinder {
                center,
                radius: 0.4,
                half_height: 2.0,
            },
            _ => cube_mesh(center, 0.8, k % 8 == 3),
        });
    }
    let prims: Vec<Primitive> = shapes
        .iter()
        .map(|s| Primitive::new(s).expect("valid"))
        .collect();
    let world = World::new(shapes).expect("valid");
    let mut hits = 0;
    for _ in 0..RAYS {
        let o = point_in(&mut rng, Vec3::zeros(), 12.0);
        let d = unit(&mut rng);
        let ray = PreparedRay::new(o, d);
        let brute = prims
            .iter()
            .filter_map(|p| p.cast_ray(&ray, 30.0))
            .min_by(f64::total_cmp);
        let got = world.cast_ray(o, d, 30.0);
        assert_eq!(got, brute, "o {o:?} d {d:?}");
        hits += usize::from(got.is_some());
        // The hinted path must agree whatever the hint.
        let hinted = world
            .cast_prepared(&ray, 30.0, Some((hits % 60) as u32))
            .map(|h| h.1);
        assert_eq!(hinted, brute);
    }
    assert!(hits > RAYS / 10, "only {hits} hits");
}

/// The top-level ray BVH (4-wide, f32 boxes) against brute force on random scenes of
/// 1–300 obstacles, from tiny to kilometre-wide, with rays from inside, from far
/// away and along the axes (whose slabs are degenerate).
#[test]
fn top_level_ray_bvh_matches_brute_force_on_random_scenes() {
    let mut rng = rng(21);
    for scene in 0..40 {
        let n = [1, 2, 5, 17, 60, 300][scene % 6];
        let spread = [0.05, 3.0, 40.0, 1000.0][scene % 4];
        let size = spread * [0.02, 0.2][scene % 2];
        let mut shapes = Vec::new();
        for k in 0..n {
            let center = point_in(&mut rng, Vec3::new(7.0, -3.0, 2.0), spread);
            let r = size * (0.2 + (k % 5) as f64 * 0.3);
            shapes.push(match k % 5 {
                0 => ObstacleShape::Sphere { center, radius: r },
                4 => ObstacleShape::Ellipsoid {
                    center,
                    semi_axes: Vec3::new(r, 0.2 * r, 1.3 * r),
                    rotation: Rot3::from_euler_angles(k as f64, 1.0, -(k as f64)),
                },
                1 => ObstacleShape::Box {
                    center,
                    half_extents: Vec3::new(r, 0.5 * r, 0.8 * r),
                    yaw: k as f64,
                },
                2 => ObstacleShape::Cylinder {
                    center,
                    radius: r,
                    half_height: 1.5 * r,
                },
                _ => cube_mesh(center, r, k % 8 == 3),
            });
        }
        let prims: Vec<Primitive> = shapes
            .iter()
            .map(|s| Primitive::new(s).expect("valid"))
            .collect();
        let world = World::new(shapes).expect("valid");
        let reach = 4.0 * spread;
        for i in 0..2000 {
            let o = point_in(
                &mut rng,
                Vec3::new(7.0, -3.0, 2.0),
                spread * [1.2, 30.0][i % 2],
            );
            let d = if i % 7 == 0 {
                let mut d = Vec3::zeros();
                d[i % 3] = if i % 2 == 0 { 1.0 } else { -1.0 };
                d
            } else {
                unit(&mut rng)
            };
            let max_t = if i % 5 == 0 { f64::INFINITY } else { reach };
            let ray = PreparedRay::new(o, d);
            let brute = prims
                .iter()
                .filter_map(|p| p.cast_ray(&ray, max_t))
                .min_by(f64::total_cmp);
            assert_eq!(
                world.cast_ray(o, d, max_t),
                brute,
                "scene {scene} o {o:?} d {d:?} max_t {max_t}"
            );
        }
    }
}

#[test]
fn ray_from_inside_a_solid_hits_at_zero() {
    let c = Vec3::new(2.0, 0.0, 0.0);
    let world = World::new(vec![
        ObstacleShape::Sphere {
            center: c,
            radius: 1.0,
        },
        ObstacleShape::Box {
            center: c + Vec3::new(0.0, 5.0, 0.0),
            half_extents: Vec3::repeat(1.0),
            yaw: 0.4,
        },
        ObstacleShape::Cylinder {
            center: c + Vec3::new(0.0, -5.0, 0.0),
            radius: 1.0,
            half_height: 1.0,
        },
        cube_mesh(c + Vec3::new(0.0, 0.0, 5.0), 1.0, true),
        ObstacleShape::Ellipsoid {
            center: c + Vec3::new(0.0, 0.0, -5.0),
            semi_axes: Vec3::new(1.0, 0.5, 0.4),
            rotation: Rot3::from_euler_angles(0.3, 0.2, 0.1),
        },
    ])
    .expect("valid");
    let mut rng = rng(6);
    for offset in [0.0, 5.0, -5.0] {
        let inside = c + Vec3::new(0.1, offset, 0.2);
        for _ in 0..100 {
            assert_eq!(world.cast_ray(inside, unit(&mut rng), 10.0), Some(0.0));
        }
    }
    let inside_ellipsoid = c + Vec3::new(0.1, 0.1, -5.1);
    for _ in 0..100 {
        assert_eq!(
            world.cast_ray(inside_ellipsoid, unit(&mut rng), 10.0),
            Some(0.0)
        );
    }
    let inside_mesh = c + Vec3::new(0.3, -0.2, 5.1);
    assert!(world.contains(inside_mesh));
    for _ in 0..100 {
        assert_eq!(world.cast_ray(inside_mesh, unit(&mut rng), 10.0), Some(0.0));
    }
    // From outside, the surface distance.
    assert_eq!(world.cast_ray(Vec3::zeros(), Vec3::x(), 10.0), Some(1.0));
    assert!(world.cast_ray(Vec3::zeros(), Vec3::x(), 1.0).is_none());
    assert!(world.cast_ray(Vec3::zeros(), -Vec3::x(), 10.0).is_none());
}

#[test]
fn ray_inside_a_shell_sees_its_wall() {
    // A square tube along x (four walls, open ends): an open mesh, i.e. a shell.
    let v = |x: f64, y: f64, z: f64| Vec3::new(x, y, z);
    let vertices = vec![
        v(0.0, -1.0, -1.0),
        v(0.0, 1.0, -1.0),
        v(0.0, 1.0, 1.0),
        v(0.0, -1.0, 1.0),
        v(10.0, -1.0, -1.0),
        v(10.0, 1.0, -1.0),
        v(10.0, 1.0, 1.0),
        v(10.0, -1.0, 1.0),
    ];
    let mut triangles = Vec::new();
    for k in 0..4u32 {
        let (a, b) = (k, (k + 1) % 4);
        triangles.push([a, b, b + 4]);
        triangles.push([a, b + 4, a + 4]);
    }
    let world = World::new(vec![ObstacleShape::Mesh {
        vertices,
        triangles,
    }])
    .expect("valid");
    let p = Vec3::new(5.0, 0.0, 0.25);
    assert!(!world.contains(p));
    let up = world.cast_ray(p, Vec3::z(), 10.0).expect("ceiling");
    assert!((up - 0.75).abs() < 1e-12);
    let left = world.cast_ray(p, Vec3::y(), 10.0).expect("wall");
    assert!((left - 1.0).abs() < 1e-12);
    assert!(world.cast_ray(p, Vec3::x(), 10.0).is_none(), "open end");
    let n = world.nearest(p).expect("non-empty");
    assert!(
        (n.distance - 0.75).abs() < 1e-12,
        "unsigned distance to the ceiling"
    );
}
