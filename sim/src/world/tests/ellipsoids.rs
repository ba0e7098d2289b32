//! Ellipsoid obstacles (thesis eq. `equ:ch4:ellipsoid`) in the world: queries, rays and
//! the depth camera against the defining properties, parry's ball in the frame scaled
//! to the unit sphere, and twins that describe the same solid differently.

use std::f64::consts::FRAC_PI_2;

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::{Pose, Rot3, Vec3};
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::Ball;
use rand::Rng;

use super::queries::check_against_sdf;
use super::{point_in, rng, unit};
use crate::world::primitive::Primitive;
use crate::world::ray::PreparedRay;
use crate::world::{DepthCamera, DepthCameraParams, ObstacleShape, World};

/// The thesis's §4 example obstacle (centre [5, 3, −3], a = 5, b = 7, c = 2), tilted.
fn thesis_ellipsoid() -> Ellipsoid {
    Ellipsoid::new(
        Vec3::new(5.0, 3.0, -3.0),
        Vec3::new(5.0, 7.0, 2.0),
        Rot3::from_euler_angles(0.4, -0.3, 1.2),
    )
    .expect("valid")
}

fn shape(e: &Ellipsoid) -> ObstacleShape {
    ObstacleShape::from(*e)
}

#[test]
fn ellipsoid_with_equal_axes_is_the_sphere() {
    let c = Vec3::new(1.0, -2.0, 3.0);
    let shape = ObstacleShape::Ellipsoid {
        center: c,
        semi_axes: Vec3::repeat(1.5),
        rotation: Rot3::from_euler_angles(0.3, 1.1, -2.0),
    };
    check_against_sdf(shape, |p| (p - c).norm() - 1.5, c, 3.0);
}

#[test]
fn nearest_ellipsoid_point_is_exact() {
    let e = thesis_ellipsoid();
    let world = World::new(vec![shape(&e)]).expect("valid");
    let mut rng = rng(31);
    let samples: Vec<Vec3> = (0..20_000)
        .map(|_| e.to_world(&e.semi_axes.component_mul(&unit(&mut rng))))
        .collect();
    for i in 0..400 {
        let p = point_in(&mut rng, e.center, 12.0);
        let n = world.nearest(p).expect("one obstacle");
        assert_eq!(n.obstacle_index, 0);
        // On the surface, along the normal, and no farther than any surface sample.
        assert!(e.implicit(&n.point).abs() < 1e-12, "{p:?}");
        let offset = p - n.point;
        assert!((offset.norm() - n.distance.abs()).abs() < 1e-9);
        let normal = e.gradient(&n.point).normalize();
        assert!(offset.cross(&normal).norm() < 1e-7 * (1.0 + offset.norm()));
        if i % 8 == 0 {
            let best = samples
                .iter()
                .map(|s| (p - s).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(n.distance.abs() <= best + 1e-9, "{p:?}");
        }
        // Sign, containment, clearance and collision agree.
        if n.distance.abs() > 1e-9 {
            assert_eq!(world.contains(p), n.distance < 0.0, "{p:?}");
        }
        assert!((world.clearance(p, 0.4) - (n.distance - 0.4)).abs() < 1e-12);
        if n.distance > 1e-9 {
            assert!(world.collides_sphere(p, n.distance + 1e-9));
            assert!(!world.collides_sphere(p, n.distance - 1e-9));
        } else {
            assert!(world.collides_sphere(p, 1e-9));
        }
    }
    // At the centre: the shortest semi-axis, inside.
    let n = world.nearest(e.center).expect("one obstacle");
    assert!((n.distance + 2.0).abs() < 1e-12, "{n:?}");
    assert!(world.contains(e.center) && world.collides_sphere(e.center, 0.01));
}

#[test]
fn twin_with_permuted_axes_is_the_same_solid() {
    // (a, b, c) with R equals (b, a, c) with R·Rz(90°): the body x and y swap.
    let e = thesis_ellipsoid();
    let twin = Ellipsoid::new(
        e.center,
        Vec3::new(e.semi_axes.y, e.semi_axes.x, e.semi_axes.z),
        e.rotation * Rot3::from_axis_angle(&Vec3::z_axis(), FRAC_PI_2),
    )
    .expect("valid");
    let (a, b) = (
        World::new(vec![shape(&e)]).expect("valid"),
        World::new(vec![shape(&twin)]).expect("valid"),
    );
    let mut rng = rng(32);
    let mut hits = 0;
    for _ in 0..2000 {
        let p = point_in(&mut rng, e.center, 12.0);
        let (na, nb) = (a.nearest(p).expect("one"), b.nearest(p).expect("one"));
        assert!((na.distance - nb.distance).abs() < 1e-9, "{p:?}");
        if na.distance.abs() > 1e-9 {
            assert_eq!(a.contains(p), b.contains(p));
        }
        let d = unit(&mut rng);
        match (a.cast_ray(p, d, 40.0), b.cast_ray(p, d, 40.0)) {
            (Some(ta), Some(tb)) => {
                hits += 1;
                assert!((ta - tb).abs() < 1e-9, "{p:?} {d:?}: {ta} vs {tb}");
            }
            (None, None) => {}
            (ta, tb) => panic!("{p:?} {d:?}: {ta:?} vs {tb:?}"),
        }
    }
    assert!(hits > 100, "only {hits} hits");
}

#[test]
fn ellipsoid_ray_agrees_with_parry_ball_in_the_scaled_frame() {
    // x ↦ S⁻¹Rᵀ(x − c) maps the ellipsoid onto the unit ball and keeps the ray
    // parameter t (in units of the unit world direction).
    let e = thesis_ellipsoid();
    let prim = Primitive::new(&shape(&e)).expect("valid");
    let ball = Ball::new(1.0);
    let mut rng = rng(33);
    let mut hits = 0;
    for _ in 0..20_000 {
        let o = point_in(&mut rng, e.center, 14.0);
        let d = (e.center + point_in(&mut rng, Vec3::zeros(), 6.0) - o).normalize();
        let ours = prim.cast_ray(&PreparedRay::new(o, d), 100.0);
        let scaled = Ray::new(
            e.to_local(&o).component_div(&e.semi_axes).into(),
            e.rotation
                .inverse_transform_vector(&d)
                .component_div(&e.semi_axes),
        );
        let parry = ball.cast_local_ray(&scaled, 100.0, true);
        match (ours, parry) {
            (Some(a), Some(b)) => {
                hits += 1;
                assert!((a - b).abs() < 1e-9, "o {o:?} d {d:?}: {a} vs parry {b}");
            }
            (None, None) => {}
            (Some(t), None) | (None, Some(t)) => {
                // Grazing: stepping on along the ray must leave the solid.
                let exit = prim.cast_ray(&PreparedRay::new(o + d * (t + 1e-6), d), 100.0);
                assert!(exit != Some(0.0), "o {o:?} d {d:?}: {ours:?} vs {parry:?}");
            }
        }
    }
    assert!(hits > 5000, "only {hits} hits");
}

#[test]
fn ray_from_inside_or_on_an_ellipsoid_hits_at_zero() {
    let e = thesis_ellipsoid();
    let world = World::new(vec![shape(&e)]).expect("valid");
    let mut rng = rng(34);
    for _ in 0..200 {
        let inside = e.to_world(&(e.semi_axes.component_mul(&unit(&mut rng)) * 0.9));
        assert_eq!(world.cast_ray(inside, unit(&mut rng), 10.0), Some(0.0));
    }
    // From outside along a body axis: the surface at the semi-axis.
    let axis = e.rotation * Vec3::y();
    let from = e.center + axis * 10.0;
    let t = world.cast_ray(from, -axis, 20.0).expect("hit");
    assert!((t - 3.0).abs() < 1e-12, "{t}");
    assert!(
        world.cast_ray(from, -axis, 3.0).is_none(),
        "max_t is exclusive"
    );
    assert!(world.cast_ray(from, axis, 20.0).is_none(), "behind");
}

#[test]
fn camera_sees_the_ellipsoid_surface() {
    let e = thesis_ellipsoid();
    let world = World::new(vec![shape(&e)]).expect("valid");
    let cam = DepthCamera::new(DepthCameraParams {
        width: 81,
        height: 61,
        noise_std: 0.0,
        range_max: 30.0,
        ..Default::default()
    })
    .expect("valid");
    // 12 m out along the body x axis (a = 5), looking back at the centre: the optical
    // axis meets the surface 7 m away.
    let axis = e.rotation * Vec3::x();
    let pose = Pose::from_parts(
        (e.center + axis * 12.0).into(),
        aviary_interfaces::math::Quat::rotation_between(&Vec3::x(), &-axis).expect("not opposite"),
    );
    let mut out = Vec::new();
    cam.capture(&world, &pose, &mut rng(0), &mut out);
    assert!(out.len() > 500, "{} points", out.len());
    for p in &out {
        let w = pose * Vec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))
            + pose.translation.vector;
        assert!(e.signed_distance(&w).abs() < 1e-5, "{w:?} off the surface");
    }
    let axis_point = out
        .iter()
        .find(|p| p[1] == 0.0 && p[2] == 0.0)
        .expect("centre ray");
    assert!(
        (f64::from(axis_point[0]) - 7.0).abs() < 1e-5,
        "{axis_point:?}"
    );
}

#[test]
fn random_ellipsoid_fields_match_brute_force_rays() {
    let mut rng = rng(35);
    let shapes: Vec<ObstacleShape> = (0..40)
        .map(|_| {
            let e = Ellipsoid::new(
                point_in(&mut rng, Vec3::zeros(), 15.0),
                Vec3::new(
                    rng.random_range(0.05..7.0),
                    rng.random_range(0.05..7.0),
                    rng.random_range(0.05..7.0),
                ),
                Rot3::from_scaled_axis(unit(&mut rng) * rng.random_range(0.0..3.1)),
            )
            .expect("valid");
            shape(&e)
        })
        .collect();
    let prims: Vec<Primitive> = shapes
        .iter()
        .map(|s| Primitive::new(s).expect("valid"))
        .collect();
    let world = World::new(shapes).expect("valid");
    let mut hits = 0;
    for _ in 0..5000 {
        let o = point_in(&mut rng, Vec3::zeros(), 20.0);
        let d = unit(&mut rng);
        let ray = PreparedRay::new(o, d);
        let brute = prims
            .iter()
            .filter_map(|p| p.cast_ray(&ray, 50.0))
            .min_by(f64::total_cmp);
        let got = world.cast_ray(o, d, 50.0);
        assert_eq!(got, brute, "o {o:?} d {d:?}");
        hits += usize::from(got.is_some());
        // The BVH's nearest agrees with the brute-force minimum over the obstacles.
        let best = prims
            .iter()
            .map(|p| p.project(&o.into()).0)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(world.nearest(o).expect("non-empty").distance, best);
    }
    assert!(hits > 1000, "only {hits} hits");
}

#[test]
fn scenario_ellipsoid_is_rotated_roll_pitch_yaw() {
    use aviary_interfaces::scenario::{ObstacleConfig, WorldConfig};
    let cfg = WorldConfig {
        obstacles: vec![ObstacleConfig::Ellipsoid {
            center: [1.0, 2.0, 3.0],
            semi_axes: [7.0, 1.0, 0.5],
            // Yaw 90°: the long body x axis along world y.
            rotation_deg: [0.0, 0.0, 90.0],
        }],
    };
    let world = crate::scene::world_from_config(&cfg).expect("valid");
    let c = Vec3::new(1.0, 2.0, 3.0);
    assert!(world.contains(c + Vec3::new(0.0, 6.5, 0.0)));
    assert!(!world.contains(c + Vec3::new(1.5, 0.0, 0.0)));
    let n = world.nearest(c).expect("one");
    assert!((n.distance + 0.5).abs() < 1e-12, "{n:?}");
}
