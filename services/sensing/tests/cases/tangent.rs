//! T_i of eq. equ:ch4:optProblem: constraints h1 = h2 = 0, tangency, global optimality
//! over the contact circle, random tangents, the heading test and the errors.

use std::f64::consts::TAU;

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::Vec3;
use aviary_sensing::{
    heading_intersects, random_tangent_direction, tangent_direction, ContactCircle,
    TangentDirection, TangentError,
};
use rand::Rng;
use rand_pcg::Pcg64;

use super::ellipsoids::{random_ellipsoid, rng, unit};

/// An ellipsoid, a vehicle position outside it and a heading: a third of the headings
/// aim inside the ellipsoid (the common avoidance case), the rest are random.
fn scene(r: &mut Pcg64, case: usize) -> (Ellipsoid, Vec3, Vec3) {
    let e = random_ellipsoid(r, 0.2, 4.0);
    let p0 = loop {
        let p = e.center + unit(r) * r.random_range(0.5..12.0);
        if e.implicit(&p) > 1e-3 {
            break p;
        }
    };
    let heading = if case.is_multiple_of(3) {
        let target = e.to_world(&(unit(r) * 0.5).component_mul(&e.semi_axes));
        (target - p0).normalize()
    } else {
        unit(r)
    };
    (e, p0, heading)
}

/// h₂ scaled to the sine of the angle between T and the tangent plane at P.
fn h2_scaled(e: &Ellipsoid, p0: &Vec3, p: &Vec3) -> f64 {
    let g = e.gradient(p);
    (p - p0).dot(&g) / ((p - p0).norm() * g.norm())
}

fn assert_on_cone(e: &Ellipsoid, p0: &Vec3, t: &TangentDirection) {
    assert!(
        e.implicit(&t.point).abs() < 1e-9,
        "h1 = {}",
        e.implicit(&t.point)
    );
    assert!(
        h2_scaled(e, p0, &t.point).abs() < 1e-9,
        "h2 = {}",
        h2_scaled(e, p0, &t.point)
    );
    assert!((t.direction.norm() - 1.0).abs() < 1e-12);
    assert!(((t.point - p0).normalize() - t.direction).norm() < 1e-12);
}

#[test]
fn touching_point_satisfies_h1_and_h2() {
    let mut r = rng(21);
    for case in 0..300 {
        let (e, p0, a) = scene(&mut r, case);
        let t = tangent_direction(&e, &p0, &a).expect("outside");
        assert_on_cone(&e, &p0, &t);
        assert!((t.cosine - t.direction.dot(&a)).abs() < 1e-12);
    }
}

#[test]
fn the_tangent_ray_touches_but_never_enters() {
    let mut r = rng(22);
    for case in 0..200 {
        let (e, p0, a) = scene(&mut r, case);
        let t = tangent_direction(&e, &p0, &a).expect("outside");
        let reach = (t.point - p0).norm();
        for k in 1..=400 {
            let s = 3.0 * reach * f64::from(k) / 400.0;
            let h = e.implicit(&(p0 + t.direction * s));
            assert!(h >= -1e-9, "case {case}: enters at s = {s} (h1 = {h})");
        }
        // The ray touches exactly at P; the interval is a single (double) point.
        assert!(e.implicit(&(p0 + t.direction * reach)).abs() < 1e-9);
    }
}

#[test]
fn no_tangent_of_the_contact_circle_has_a_larger_cosine() {
    let mut r = rng(23);
    let dense = 20_000;
    for case in 0..150 {
        let (e, p0, a) = scene(&mut r, case);
        let best = tangent_direction(&e, &p0, &a).expect("outside");
        // Any reference direction: the circle is the same set of touching points.
        let circle = ContactCircle::new(&e, &p0, &unit(&mut r)).expect("outside");
        let sampled = (0..dense)
            .map(|k| circle.tangent(TAU * k as f64 / dense as f64, &a).cosine)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            sampled <= best.cosine + 1e-12,
            "case {case}: sampled {sampled} > solved {}",
            best.cosine
        );
        // And the solution is not worse than the dense grid by more than its spacing.
        assert!(best.cosine - sampled < 1e-6, "case {case}");
        // Every sample lies on the tangent cone too (the circle parametrises it).
        let any = circle.tangent(r.random_range(0.0..TAU), &a);
        assert_on_cone(&e, &p0, &any);
    }
}

#[test]
fn a_sphere_dead_ahead_is_passed_on_the_left_at_the_cone_angle() {
    // Sphere radius 1 at distance 4 along +x: every tangent makes asin(1/4) with +x.
    let e = Ellipsoid::axis_aligned(Vec3::new(4.0, 0.0, 1.0), Vec3::repeat(1.0)).expect("valid");
    let p0 = Vec3::new(0.0, 0.0, 1.0);
    let t = tangent_direction(&e, &p0, &Vec3::x()).expect("outside");
    let half_angle = (1.0_f64 / 4.0).asin();
    assert!((t.cosine - half_angle.cos()).abs() < 1e-12, "{t:?}");
    // The tie rule: the leftmost tangent (e3 × a = +y).
    let left = Vec3::new(half_angle.cos(), half_angle.sin(), 0.0);
    assert!((t.direction - left).norm() < 1e-9, "{t:?}");
}

#[test]
fn an_elongated_obstacle_ahead_is_passed_round_its_nearer_edge() {
    // A 6 m wide, 1 m tall slab 5 m ahead, centred 1 m to the right (−y): going over
    // or under (0.5 m) is nearer the heading than round the sides (2 m / 4 m).
    let e = Ellipsoid::axis_aligned(Vec3::new(5.0, -1.0, 0.0), Vec3::new(0.5, 3.0, 0.5))
        .expect("valid");
    let t = tangent_direction(&e, &Vec3::zeros(), &Vec3::x()).expect("outside");
    assert!(
        t.direction.z.abs() > 0.05 && t.direction.y.abs() < 0.05,
        "{t:?}"
    );
    // Made tall instead of wide: round the left (+y) side, the nearer edge.
    let e = Ellipsoid::axis_aligned(Vec3::new(5.0, -1.0, 0.0), Vec3::new(0.5, 1.5, 3.0))
        .expect("valid");
    let t = tangent_direction(&e, &Vec3::zeros(), &Vec3::x()).expect("outside");
    assert!(t.direction.y > 0.05 && t.direction.z.abs() < 1e-6, "{t:?}");
}

#[test]
fn a_heading_that_misses_gets_the_nearest_tangent() {
    // Heading along +x past a sphere to the left: the best tangent is the one on the
    // right limb, and it is nearer the heading than the direction to the centre.
    let e = Ellipsoid::axis_aligned(Vec3::new(4.0, 3.0, 0.0), Vec3::repeat(1.0)).expect("valid");
    let p0 = Vec3::zeros();
    assert!(!heading_intersects(&e, &p0, &Vec3::x()));
    let t = tangent_direction(&e, &p0, &Vec3::x()).expect("outside");
    let to_centre = e.center.normalize();
    assert!(t.cosine > to_centre.x, "{t:?}");
    // In the plane of the heading and the centre, on the heading's side.
    assert!(t.direction.z.abs() < 1e-9 && t.direction.y > 0.0);
    let expect = (3.0_f64.atan2(4.0) - (1.0_f64 / 5.0).asin()).cos();
    assert!((t.cosine - expect).abs() < 1e-12, "{t:?}");
}

#[test]
fn the_thesis_single_obstacle_case_has_a_tangent() {
    // Thesis ch. 4 single-obstacle scenario: start (5, 12, 2), goal (5, −6, 1),
    // ellipsoid centre (5, 3, −3), semi-axes (5, 7, 2).
    let e = Ellipsoid::axis_aligned(Vec3::new(5.0, 3.0, -3.0), Vec3::new(5.0, 7.0, 2.0))
        .expect("valid");
    let s0 = Vec3::new(5.0, 12.0, 2.0);
    let a = (Vec3::new(5.0, -6.0, 1.0) - s0).normalize();
    let t = tangent_direction(&e, &s0, &a).expect("outside");
    assert_on_cone(&e, &s0, &t);
    assert!(t.cosine > 0.9 && t.cosine <= 1.0, "{t:?}");
    let mut r = rng(24);
    for _ in 0..20 {
        let random = random_tangent_direction(&e, &s0, &a, &mut r).expect("outside");
        assert_on_cone(&e, &s0, &random);
        assert!(random.cosine <= t.cosine + 1e-12);
    }
}

#[test]
fn random_tangents_lie_on_the_cone_and_cover_the_circle() {
    let mut r = rng(25);
    let (e, p0, a) = scene(&mut r, 1);
    let mut seeded = rng(26);
    let draws: Vec<TangentDirection> = (0..4000)
        .map(|_| random_tangent_direction(&e, &p0, &a, &mut seeded).expect("outside"))
        .collect();
    for t in &draws {
        assert_on_cone(&e, &p0, t);
    }
    // θ uniform on [0, 2π): mean of e^{iθ} ≈ 0 (σ = 1/√(2n) ≈ 0.011), every octant hit.
    let (c, s) = draws.iter().fold((0.0, 0.0), |(c, s), t| {
        (c + t.angle.cos(), s + t.angle.sin())
    });
    assert!((c / 4000.0).abs() < 0.05 && (s / 4000.0).abs() < 0.05);
    let mut octants = [0usize; 8];
    for t in &draws {
        octants[((t.angle / TAU * 8.0) as usize).min(7)] += 1;
    }
    assert!(octants.iter().all(|&n| n > 400), "{octants:?}");
    // Reproducible from the seed.
    let again = random_tangent_direction(&e, &p0, &a, &mut rng(26)).expect("outside");
    assert_eq!(again, draws[0]);
}

#[test]
fn heading_intersects_is_the_ray_test() {
    let e =
        Ellipsoid::axis_aligned(Vec3::new(5.0, 0.0, 0.0), Vec3::new(1.0, 2.0, 0.5)).expect("valid");
    let p0 = Vec3::zeros();
    assert!(heading_intersects(&e, &p0, &Vec3::x()));
    assert!(heading_intersects(&e, &p0, &Vec3::new(5.0, 1.9, 0.0)));
    assert!(!heading_intersects(&e, &p0, &-Vec3::x()), "behind");
    assert!(
        !heading_intersects(&e, &p0, &Vec3::new(5.0, 0.0, 0.6)),
        "above"
    );
    assert!(!heading_intersects(&e, &p0, &Vec3::zeros()));
    assert!(!heading_intersects(&e, &Vec3::repeat(f64::NAN), &Vec3::x()));
    assert!(heading_intersects(&e, &e.center, &Vec3::z()), "from inside");
    // The optimal tangent turned slightly outwards misses; turned inwards hits.
    let mut r = rng(27);
    for case in 0..100 {
        let (e, p0, a) = scene(&mut r, case);
        let t = tangent_direction(&e, &p0, &a).expect("outside");
        let inward = (e.center - t.point).normalize();
        let outward = e.gradient(&t.point).normalize();
        assert!(
            heading_intersects(&e, &p0, &(t.direction + inward * 1e-4)),
            "{case}"
        );
        assert!(
            !heading_intersects(&e, &p0, &(t.direction + outward * 1e-4)),
            "{case}"
        );
    }
}

#[test]
fn inside_on_or_invalid_input_is_an_error() {
    let e = Ellipsoid::axis_aligned(Vec3::zeros(), Vec3::new(1.0, 2.0, 3.0)).expect("valid");
    assert!(matches!(
        tangent_direction(&e, &Vec3::zeros(), &Vec3::x()),
        Err(TangentError::NotOutside { .. })
    ));
    assert!(matches!(
        tangent_direction(&e, &Vec3::new(0.5, 0.5, 0.5), &Vec3::x()),
        Err(TangentError::NotOutside { .. })
    ));
    assert!(
        matches!(
            tangent_direction(&e, &Vec3::new(0.0, 2.0, 0.0), &Vec3::x()),
            Err(TangentError::NotOutside { .. })
        ),
        "on the surface"
    );
    assert_eq!(
        tangent_direction(&e, &Vec3::new(f64::NAN, 9.0, 0.0), &Vec3::x()),
        Err(TangentError::NonFinite { what: "p0" })
    );
    assert_eq!(
        tangent_direction(
            &e,
            &Vec3::new(5.0, 0.0, 0.0),
            &Vec3::new(f64::INFINITY, 0.0, 0.0)
        ),
        Err(TangentError::NonFinite { what: "heading" })
    );
    assert_eq!(
        tangent_direction(&e, &Vec3::new(5.0, 0.0, 0.0), &Vec3::zeros()),
        Err(TangentError::ZeroHeading)
    );
    assert!(matches!(
        random_tangent_direction(&e, &Vec3::zeros(), &Vec3::x(), &mut rng(1)),
        Err(TangentError::NotOutside { .. })
    ));
    // Just outside and very far: still a tangent on the cone.
    for p0 in [Vec3::new(1.0 + 1e-6, 0.0, 0.0), Vec3::new(1e6, -2e6, 3e5)] {
        let t = tangent_direction(&e, &p0, &-p0).expect("outside");
        assert!(
            e.implicit(&t.point).abs() < 1e-9 && t.cosine.is_finite(),
            "{t:?}"
        );
    }
}
