//! The ellipsoid of thesis eq. `equ:ch4:ellipsoid`: defining properties of its exact
//! nearest point, signed distance, ray interval and bounding box.

use aviary_interfaces::geometry::{Ellipsoid, EllipsoidError};
use aviary_interfaces::math::{Rot3, Vec3};

/// SplitMix64 (the crate has no `rand` dev-dependency): uniform f64 in [lo, hi).
struct Rng(u64);

impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / (u64::MAX as f64 + 1.0)
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
    fn rotation(&mut self) -> Rot3 {
        Rot3::from_euler_angles(
            self.range(-3.2, 3.2),
            self.range(-1.6, 1.6),
            self.range(-3.2, 3.2),
        )
    }
    /// A random ch4-sized ellipsoid (semi-axes 0.5–7 m), rotated.
    fn ellipsoid(&mut self) -> Ellipsoid {
        let center = Vec3::new(
            self.range(-20.0, 20.0),
            self.range(-20.0, 20.0),
            self.range(-20.0, 20.0),
        );
        let axes = Vec3::new(
            self.range(0.5, 7.0),
            self.range(0.5, 7.0),
            self.range(0.5, 7.0),
        );
        Ellipsoid::new(center, axes, self.rotation()).expect("valid ellipsoid")
    }
}

/// Query points that exercise every branch: generic, inside, outside, far, on the
/// surface, on each principal plane and axis (local), at the centre.
fn probes(e: &Ellipsoid, rng: &mut Rng) -> Vec<Vec3> {
    let s = e.semi_axes;
    let mut local = vec![Vec3::zeros()];
    for _ in 0..20 {
        let u = rng.unit();
        for k in [0.0, 0.2, 0.5, 0.9, 0.999, 1.0, 1.001, 1.5, 4.0, 100.0] {
            local.push(s.component_mul(&u) * k);
        }
        for axis in 0..3 {
            let mut on_plane = s.component_mul(&u) * rng.range(0.0, 2.0);
            on_plane[axis] = 0.0;
            local.push(on_plane);
            let mut on_axis = Vec3::zeros();
            on_axis[axis] = s[axis] * rng.range(-2.0, 2.0);
            local.push(on_axis);
            // Just off the plane or axis (the ill-conditioned neighbourhoods).
            let eps = 10f64.powf(rng.range(-15.0, -5.0)) * s.max();
            local.push(on_plane + rng.unit() * eps);
            local.push(on_axis + rng.unit() * eps);
        }
    }
    local.iter().map(|q| e.to_world(q)).collect()
}

fn scale(e: &Ellipsoid) -> f64 {
    e.semi_axes.max()
}

/// Some ellipsoids including the degenerate ones (spheroids, a sphere).
fn cases(rng: &mut Rng) -> Vec<Ellipsoid> {
    let mut out: Vec<Ellipsoid> = (0..30).map(|_| rng.ellipsoid()).collect();
    for axes in [
        Vec3::new(5.0, 7.0, 2.0), // thesis §4 example (a = 5, b = 7, c = 2)
        Vec3::new(3.0, 3.0, 1.0),
        Vec3::new(1.0, 3.0, 3.0),
        Vec3::new(3.0, 1.0, 3.0),
        Vec3::new(2.0, 2.0, 2.0),
        Vec3::new(0.01, 6.0, 6.0),
    ] {
        out.push(Ellipsoid::new(Vec3::new(5.0, 3.0, -3.0), axes, rng.rotation()).unwrap());
        out.push(Ellipsoid::axis_aligned(Vec3::zeros(), axes).unwrap());
    }
    out
}

#[test]
fn nearest_point_is_on_the_surface() {
    let mut rng = Rng(1);
    for e in cases(&mut rng) {
        for p in probes(&e, &mut rng) {
            let x = e.nearest_point(&p);
            assert!(
                e.implicit(&x).abs() < 1e-12,
                "{e:?} {p:?}: h1 = {}",
                e.implicit(&x)
            );
        }
    }
}

#[test]
fn offset_to_the_nearest_point_is_along_the_normal() {
    let mut rng = Rng(2);
    for e in cases(&mut rng) {
        for p in probes(&e, &mut rng) {
            let x = e.nearest_point(&p);
            let offset = p - x;
            if offset.norm() < 1e-9 * scale(&e) {
                continue;
            }
            let n = e.gradient(&x).normalize();
            let sin = offset.normalize().cross(&n).norm();
            assert!(sin < 1e-7, "{e:?} {p:?}: sin = {sin}");
            // Outward from outside points, inward from inside points.
            assert_eq!(offset.dot(&n) > 0.0, !e.contains(&p), "{e:?} {p:?}");
        }
    }
}

#[test]
fn nearest_point_is_no_farther_than_any_surface_sample() {
    let mut rng = Rng(3);
    for e in cases(&mut rng).into_iter().step_by(3) {
        let samples: Vec<Vec3> = (0..10_000)
            .map(|_| e.to_world(&e.semi_axes.component_mul(&rng.unit())))
            .collect();
        for p in probes(&e, &mut rng).into_iter().step_by(5) {
            let d = (p - e.nearest_point(&p)).norm();
            let best = samples
                .iter()
                .map(|s| (p - s).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(d <= best + 1e-9 * scale(&e), "{e:?} {p:?}: {d} > {best}");
        }
    }
}

#[test]
fn signed_distance_sign_matches_contains_and_magnitude_the_nearest_point() {
    let mut rng = Rng(4);
    for e in cases(&mut rng) {
        for p in probes(&e, &mut rng) {
            let sd = e.signed_distance(&p);
            assert!((sd.abs() - (p - e.nearest_point(&p)).norm()).abs() < 1e-9);
            if e.contains(&p) {
                assert!(sd <= 0.0, "{e:?} {p:?}: inside but sd = {sd}");
            } else {
                assert!(sd >= 0.0, "{e:?} {p:?}: outside but sd = {sd}");
            }
            if e.implicit(&p).abs() > 1e-6 {
                assert_ne!(sd, 0.0);
            }
        }
    }
}

#[test]
fn ray_entry_and_exit_lie_on_the_surface() {
    let mut rng = Rng(5);
    for e in cases(&mut rng) {
        let mut hits = 0;
        for _ in 0..300 {
            let origin = e.center + rng.unit() * rng.range(0.0, 3.0 * scale(&e));
            // Aim near the ellipsoid so that most lines hit; any length of dir.
            let target = e.center + rng.unit() * rng.range(0.0, scale(&e));
            let dir = (target - origin) * rng.range(0.01, 100.0);
            let Some((t0, t1)) = e.ray_interval(&origin, &dir) else {
                // A miss: the line's points are all outside.
                for k in -50..=50 {
                    assert!(!e.contains(&(origin + dir * (f64::from(k) * 0.1))));
                }
                continue;
            };
            hits += 1;
            assert!(t0 <= t1);
            for t in [t0, t1] {
                let h = e.implicit(&(origin + dir * t));
                assert!(h.abs() < 1e-9, "{e:?}: h1 = {h}");
            }
            // Inside between the two, outside beyond them.
            assert!(t1 - t0 < 1e-9 || e.contains(&(origin + dir * (0.5 * (t0 + t1)))));
            let margin = 1e-6 * (t1 - t0).abs().max(1.0);
            assert!(!e.contains(&(origin + dir * (t0 - margin))));
            assert!(!e.contains(&(origin + dir * (t1 + margin))));
            assert_eq!(e.contains(&origin), t0 < 0.0 && 0.0 < t1);
        }
        assert!(hits > 100, "{hits}");
    }
}

#[test]
fn ray_parameter_is_in_units_of_dir_and_zero_dir_misses() {
    let e = Ellipsoid::new(
        Vec3::new(5.0, 3.0, -3.0),
        Vec3::new(5.0, 7.0, 2.0),
        Rot3::from_euler_angles(0.3, -0.2, 1.1),
    )
    .unwrap();
    let origin = Vec3::new(-20.0, 1.0, 0.0);
    let dir = (e.center - origin).normalize();
    let (t0, t1) = e.ray_interval(&origin, &dir).expect("aimed at the centre");
    let (u0, u1) = e.ray_interval(&origin, &(dir * 4.0)).unwrap();
    assert!((u0 * 4.0 - t0).abs() < 1e-12 && (u1 * 4.0 - t1).abs() < 1e-12);
    assert_eq!(e.ray_interval(&origin, &Vec3::zeros()), None);
    // Pointing away: both crossings are behind the origin.
    let (b0, b1) = e.ray_interval(&origin, &-dir).unwrap();
    assert!(b0 < b1 && b1 < 0.0);
}

#[test]
fn rotated_ellipsoid_agrees_with_its_axis_aligned_twin_in_the_local_frame() {
    let mut rng = Rng(6);
    for e in cases(&mut rng) {
        let twin = Ellipsoid::axis_aligned(Vec3::zeros(), e.semi_axes).unwrap();
        for p in probes(&e, &mut rng) {
            let q = e.to_local(&p);
            assert!((e.to_world(&q) - p).norm() < 1e-12 * (1.0 + p.norm()));
            assert!((e.implicit(&p) - twin.implicit(&q)).abs() < 1e-9 * (1.0 + q.norm_squared()));
            assert!((e.signed_distance(&p) - twin.signed_distance(&q)).abs() < 1e-9);
            // Equal up to reflections in the local planes: where the nearest point is
            // not unique (centre, deep inside on a principal plane) the sign of a zero
            // coordinate picks one of the mirror images.
            let x = e.to_local(&e.nearest_point(&p));
            let y = twin.nearest_point(&q);
            assert!(
                (x.abs() - y.abs()).norm() < 1e-9,
                "{e:?} {q:?}: {x:?} vs {y:?}"
            );
            let g = e.rotation.inverse_transform_vector(&e.gradient(&p));
            assert!((g - twin.gradient(&q)).norm() < 1e-9 * (1.0 + g.norm()));
            let dir = rng.unit();
            let local_dir = e.rotation.inverse_transform_vector(&dir);
            match (e.ray_interval(&p, &dir), twin.ray_interval(&q, &local_dir)) {
                (Some(a), Some(b)) => {
                    assert!((a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9)
                }
                (None, None) => {}
                // A grazing line may round either way.
                (a, b) => {
                    let (t0, t1) = a.or(b).unwrap();
                    assert!((t1 - t0).abs() < 1e-4, "{a:?} vs {b:?}");
                }
            }
        }
    }
}

#[test]
fn sphere_agrees_with_the_closed_form() {
    let mut rng = Rng(7);
    for _ in 0..20 {
        let c = Vec3::new(
            rng.range(-9.0, 9.0),
            rng.range(-9.0, 9.0),
            rng.range(-9.0, 9.0),
        );
        let r = rng.range(0.1, 6.0);
        let e = Ellipsoid::new(c, Vec3::repeat(r), rng.rotation()).unwrap();
        for _ in 0..200 {
            let p = c + rng.unit() * rng.range(0.01, 4.0 * r);
            let rel = p - c;
            let x = c + rel * (r / rel.norm());
            assert!((e.nearest_point(&p) - x).norm() < 1e-9, "{p:?}");
            assert!((e.signed_distance(&p) - (rel.norm() - r)).abs() < 1e-9);
            let dir = rng.unit() * rng.range(0.5, 2.0);
            // |rel + t dir|² = r²  →  t = (−b ± √(b² − |dir|²(|rel|² − r²)))/|dir|².
            let (a, b, k) = (
                dir.norm_squared(),
                rel.dot(&dir),
                rel.norm_squared() - r * r,
            );
            let disc = b * b - a * k;
            match e.ray_interval(&p, &dir) {
                Some((t0, t1)) => {
                    assert!(disc >= -1e-9);
                    let root = disc.max(0.0).sqrt();
                    assert!((t0 - (-b - root) / a).abs() < 1e-8);
                    assert!((t1 - (-b + root) / a).abs() < 1e-8);
                }
                None => assert!(disc <= 1e-9),
            }
        }
        // At the centre every surface point is at distance r.
        assert!((e.signed_distance(&c) + r).abs() < 1e-12);
        assert!(e.implicit(&e.nearest_point(&c)).abs() < 1e-12);
    }
}

#[test]
fn aabb_is_exact() {
    let mut rng = Rng(8);
    for e in cases(&mut rng) {
        let h = e.aabb_half_extents();
        for _ in 0..2000 {
            let x = e.to_world(&e.semi_axes.component_mul(&rng.unit())) - e.center;
            assert!((0..3).all(|i| x[i].abs() <= h[i] * (1.0 + 1e-12)));
        }
        // The support point along world axis i: x = S²Rᵀeᵢ / ‖S Rᵀeᵢ‖ (local) touches
        // the box face.
        for i in 0..3 {
            let mut ei = Vec3::zeros();
            ei[i] = 1.0;
            let u = e.rotation.inverse_transform_vector(&ei);
            let su = e.semi_axes.component_mul(&u);
            let x = e.to_world(&(e.semi_axes.component_mul(&su) / su.norm()));
            assert!(e.implicit(&x).abs() < 1e-12);
            assert!((x[i] - e.center[i] - h[i]).abs() < 1e-9 * scale(&e));
        }
        assert!(h.max() <= e.bounding_radius() * (1.0 + 1e-12));
    }
}

#[test]
fn invalid_ellipsoids_are_refused_naming_the_field() {
    let ok = Vec3::new(1.0, 2.0, 3.0);
    let field = |r: Result<Ellipsoid, EllipsoidError>| match r {
        Err(
            EllipsoidError::NotFinite { field, .. } | EllipsoidError::NotPositive { field, .. },
        ) => field,
        other => panic!("expected a field error, got {other:?}"),
    };
    assert_eq!(
        field(Ellipsoid::axis_aligned(ok, Vec3::new(5.0, 0.0, 2.0))),
        "semi_axes.y"
    );
    assert_eq!(
        field(Ellipsoid::axis_aligned(ok, Vec3::new(-1.0, 1.0, 2.0))),
        "semi_axes.x"
    );
    assert_eq!(
        field(Ellipsoid::axis_aligned(ok, Vec3::new(1.0, 1.0, f64::NAN))),
        "semi_axes.z"
    );
    assert_eq!(
        field(Ellipsoid::axis_aligned(
            Vec3::new(0.0, f64::INFINITY, 0.0),
            ok
        )),
        "center.y"
    );
    let nan = Rot3::from_matrix_unchecked(aviary_interfaces::math::Mat3::from_element(f64::NAN));
    assert_eq!(field(Ellipsoid::new(ok, ok, nan)), "rotation");
    let shear = Rot3::from_matrix_unchecked(aviary_interfaces::math::Mat3::new(
        1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0,
    ));
    assert!(matches!(
        Ellipsoid::new(ok, ok, shear),
        Err(EllipsoidError::NotRotation { .. })
    ));
    let mirror = Rot3::from_matrix_unchecked(aviary_interfaces::math::Mat3::from_diagonal(
        &Vec3::new(1.0, 1.0, -1.0),
    ));
    assert!(matches!(
        Ellipsoid::new(ok, ok, mirror),
        Err(EllipsoidError::NotRotation { .. })
    ));
}

#[test]
fn rpy_degrees_compose_as_rz_ry_rx() {
    use aviary_interfaces::geometry::rotation_from_rpy_deg;
    let (roll, pitch, yaw) = (20.0_f64, -35.0_f64, 110.0_f64);
    let about = |axis: Vec3, deg: f64| {
        Rot3::from_axis_angle(
            &aviary_interfaces::nalgebra::Unit::new_normalize(axis),
            deg.to_radians(),
        )
    };
    let expected = about(Vec3::z(), yaw) * about(Vec3::y(), pitch) * about(Vec3::x(), roll);
    let r = rotation_from_rpy_deg([roll, pitch, yaw]);
    assert!((r.matrix() - expected.matrix()).amax() < 1e-12);
    assert_eq!(rotation_from_rpy_deg([0.0; 3]), Rot3::identity());
}
