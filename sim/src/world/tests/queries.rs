//! Distance, containment and collision queries against analytic answers.

use aviary_interfaces::math::Vec3;

use super::{box_sdf, cube_mesh, cylinder_sdf, point_in, rng};
use crate::world::{ObstacleShape, World};

const N: usize = 2000;

/// Every sample's nearest distance equals `sdf`, the reported point is at that distance,
/// lies on the surface (sdf ≈ 0) and `contains` agrees with the sign.
pub(super) fn check_against_sdf(
    shape: ObstacleShape,
    sdf: impl Fn(Vec3) -> f64,
    c: Vec3,
    spread: f64,
) {
    let world = World::new(vec![shape]).expect("valid shape");
    let mut rng = rng(7);
    for _ in 0..N {
        let p = point_in(&mut rng, c, spread);
        let expected = sdf(p);
        let n = world.nearest(p).expect("one obstacle");
        assert!(
            (n.distance - expected).abs() < 1e-9,
            "at {p:?}: {} vs analytic {expected}",
            n.distance
        );
        assert!(((n.point - p).norm() - expected.abs()).abs() < 1e-9);
        assert!(sdf(n.point).abs() < 1e-9, "nearest point off the surface");
        assert_eq!(n.obstacle_index, 0);
        if expected.abs() > 1e-9 {
            assert_eq!(world.contains(p), expected < 0.0, "contains at {p:?}");
        }
    }
}

#[test]
fn nearest_sphere_is_analytic() {
    let c = Vec3::new(1.0, -2.0, 3.0);
    let shape = ObstacleShape::Sphere {
        center: c,
        radius: 1.5,
    };
    check_against_sdf(shape, |p| (p - c).norm() - 1.5, c, 3.0);
}

#[test]
fn nearest_yawed_box_is_analytic() {
    let c = Vec3::new(-1.0, 2.0, 0.5);
    let he = Vec3::new(2.0, 0.5, 1.0);
    let yaw = 0.7;
    let shape = ObstacleShape::Box {
        center: c,
        half_extents: he,
        yaw,
    };
    check_against_sdf(shape, |p| box_sdf(p, c, he, yaw), c, 3.5);
}

#[test]
fn nearest_cylinder_is_analytic() {
    let c = Vec3::new(0.5, 0.5, 2.0);
    let shape = ObstacleShape::Cylinder {
        center: c,
        radius: 0.8,
        half_height: 1.5,
    };
    check_against_sdf(shape, |p| cylinder_sdf(p, c, 0.8, 1.5), c, 3.0);
}

#[test]
fn nearest_closed_mesh_is_signed_for_either_winding() {
    let c = Vec3::new(3.0, 1.0, -1.0);
    for flip in [false, true] {
        let sdf = |p| box_sdf(p, c, Vec3::repeat(1.0), 0.0);
        check_against_sdf(cube_mesh(c, 1.0, flip), sdf, c, 2.5);
    }
}

#[test]
fn nearest_open_mesh_is_unsigned_shell() {
    // The unit square in the plane z = 0 (two triangles): a shell, no inside.
    let shape = ObstacleShape::Mesh {
        vertices: vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
    };
    let sdf = |p: Vec3| {
        let dx = (p.x - p.x.clamp(0.0, 1.0)).abs();
        let dy = (p.y - p.y.clamp(0.0, 1.0)).abs();
        (dx * dx + dy * dy + p.z * p.z).sqrt()
    };
    check_against_sdf(shape, sdf, Vec3::new(0.5, 0.5, 0.0), 2.0);
}

fn three_obstacles() -> World {
    World::new(vec![
        ObstacleShape::Sphere {
            center: Vec3::new(5.0, 0.0, 0.0),
            radius: 1.0,
        },
        ObstacleShape::Box {
            center: Vec3::new(0.0, 5.0, 0.0),
            half_extents: Vec3::new(1.0, 1.0, 1.0),
            yaw: 0.3,
        },
        ObstacleShape::Cylinder {
            center: Vec3::new(-5.0, 0.0, 0.0),
            radius: 0.5,
            half_height: 2.0,
        },
    ])
    .expect("valid world")
}

#[test]
fn nearest_picks_the_closest_obstacle() {
    let world = three_obstacles();
    let sdfs = [
        |p: Vec3| (p - Vec3::new(5.0, 0.0, 0.0)).norm() - 1.0,
        |p: Vec3| box_sdf(p, Vec3::new(0.0, 5.0, 0.0), Vec3::repeat(1.0), 0.3),
        |p: Vec3| cylinder_sdf(p, Vec3::new(-5.0, 0.0, 0.0), 0.5, 2.0),
    ];
    let mut rng = rng(11);
    for _ in 0..N {
        let p = point_in(&mut rng, Vec3::zeros(), 7.0);
        let (best, d) = sdfs
            .iter()
            .map(|f| f(p))
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("three");
        let n = world.nearest(p).expect("non-empty");
        assert!((n.distance - d).abs() < 1e-9, "{} vs {d}", n.distance);
        assert_eq!(n.obstacle_index, best);
        assert!((world.clearance(p, 0.3) - (d - 0.3)).abs() < 1e-9);
    }
}

#[test]
fn collides_sphere_flips_at_the_boundary() {
    let world = three_obstacles();
    // Ball centres at known surface distances from each obstacle.
    let probes = [
        (Vec3::new(5.0, 0.0, 3.0), 2.0),  // above the sphere: 3 − 1
        (Vec3::new(0.0, 5.0, 2.5), 1.5),  // above the box top
        (Vec3::new(-5.0, 1.5, 0.0), 1.0), // beside the cylinder
    ];
    for (center, gap) in probes {
        assert!((world.clearance(center, 0.0) - gap).abs() < 1e-12);
        assert!(world.collides_sphere(center, gap + 1e-9), "{center:?}");
        assert!(world.collides_sphere(center, gap), "touching counts");
        assert!(!world.collides_sphere(center, gap - 1e-9), "{center:?}");
        assert!(world.clearance(center, gap + 0.5) < 0.0);
    }
    // A ball centred inside an obstacle collides whatever its radius.
    assert!(world.collides_sphere(Vec3::new(5.0, 0.0, 0.0), 0.01));
    assert!(world.contains(Vec3::new(-5.0, 0.2, 1.9)));
    assert!(!world.contains(Vec3::new(-5.0, 0.2, 2.1)));
}

#[test]
fn nearest_at_a_shape_centre_is_finite() {
    let c = Vec3::new(1.0, 2.0, 3.0);
    let shapes = [
        (
            ObstacleShape::Sphere {
                center: c,
                radius: 0.7,
            },
            -0.7,
        ),
        (
            ObstacleShape::Box {
                center: c,
                half_extents: Vec3::new(1.0, 0.5, 2.0),
                yaw: 0.2,
            },
            -0.5,
        ),
        (
            ObstacleShape::Cylinder {
                center: c,
                radius: 0.4,
                half_height: 1.0,
            },
            -0.4,
        ),
        (cube_mesh(c, 0.6, false), -0.6),
    ];
    for (shape, expected) in shapes {
        let world = World::new(vec![shape]).expect("valid");
        let n = world.nearest(c).expect("non-empty");
        assert!((n.distance - expected).abs() < 1e-12, "{n:?}");
        assert!(
            ((n.point - c).norm() - expected.abs()).abs() < 1e-12,
            "{n:?}"
        );
        assert!(world.collides_sphere(c, 0.01));
    }
}

#[test]
fn overlapping_solids_report_the_deepest_penetration() {
    let world = World::new(vec![
        ObstacleShape::Sphere {
            center: Vec3::zeros(),
            radius: 1.0,
        },
        ObstacleShape::Sphere {
            center: Vec3::new(0.5, 0.0, 0.0),
            radius: 3.0,
        },
    ])
    .expect("valid");
    let n = world.nearest(Vec3::zeros()).expect("non-empty");
    assert_eq!(n.obstacle_index, 1);
    assert!((n.distance + 2.5).abs() < 1e-12);
}

#[test]
fn obstacles_within_lists_each_obstacle_in_range() {
    let world = three_obstacles();
    let mut out = Vec::new();
    world.obstacles_within(Vec3::zeros(), 4.2, &mut out);
    let found: Vec<usize> = out.iter().map(|n| n.obstacle_index).collect();
    assert_eq!(found, vec![0, 1]); // sphere at 4, box at 3.81; cylinder at 4.5
    assert!((out[0].distance - 4.0).abs() < 1e-12);
    out.clear();
    world.obstacles_within(Vec3::zeros(), 3.0, &mut out);
    assert!(out.is_empty());
}

#[test]
fn empty_world_answers_nothing() {
    let world = World::new(Vec::new()).expect("empty is valid");
    assert!(world.nearest(Vec3::zeros()).is_none());
    assert_eq!(world.clearance(Vec3::zeros(), 1.0), f64::INFINITY);
    assert!(!world.collides_sphere(Vec3::zeros(), 100.0));
    assert!(!world.contains(Vec3::zeros()));
    assert!(world.cast_ray(Vec3::zeros(), Vec3::x(), 100.0).is_none());
}
