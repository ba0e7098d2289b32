//! Ellipsoid fit: recovery on full views, sanity and enclosure on partial views, the
//! bound for walls, errors (never panics, never NaN) on degenerate input.

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::Vec3;
use aviary_sensing::{
    fit_ellipsoid, EllipsoidFit, EllipsoidFitError, EllipsoidFitParams, FitMethod, MIN_FIT_POINTS,
};
use rand::Rng;

use super::ellipsoids::{
    depth_frame, gaussian, random_ellipsoid, rng, surface_points, unit, visible_points,
};

fn sorted(v: Vec3) -> [f64; 3] {
    let mut a = [v.x, v.y, v.z];
    a.sort_by(f64::total_cmp);
    a
}

/// Largest |error| of the sorted semi-axes [m].
fn axes_error(fit: &Ellipsoid, truth: &Ellipsoid) -> f64 {
    let (a, b) = (sorted(fit.semi_axes), sorted(truth.semi_axes));
    (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

/// Largest |signed distance| to `fit` of points on the true surface [m]: compares the
/// shapes including the orientation (semi-axis order is arbitrary).
fn shape_error(fit: &Ellipsoid, truth: &Ellipsoid, seed: u64) -> f64 {
    let mut r = rng(seed);
    surface_points(truth, 200, 0.0, &mut r)
        .iter()
        .map(|p| fit.signed_distance(p).abs())
        .fold(0.0, f64::max)
}

/// Finite, axes > 0, and every point inside or on (to rounding).
fn assert_sane_and_enclosing(fit: &EllipsoidFit, points: &[Vec3]) {
    let e = &fit.ellipsoid;
    assert!(
        e.center
            .iter()
            .chain(e.semi_axes.iter())
            .all(|x| x.is_finite()),
        "{fit:?}"
    );
    assert!(e.semi_axes.iter().all(|&a| a > 0.0), "{fit:?}");
    assert!(
        fit.rms_residual.is_finite() && fit.inflation >= 1.0,
        "{fit:?}"
    );
    assert_eq!(fit.points, points.len());
    let worst = points
        .iter()
        .map(|p| e.implicit(p))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(worst <= 1e-9, "a point is outside: h1 = {worst}");
}

#[test]
fn noise_free_full_views_are_recovered_exactly() {
    let mut r = rng(1);
    for _ in 0..30 {
        let truth = random_ellipsoid(&mut r, 0.5, 3.0);
        let points = surface_points(&truth, 500, 0.0, &mut r);
        let fit = fit_ellipsoid(&points, &EllipsoidFitParams::default()).expect("fits");
        assert!(matches!(fit.method, FitMethod::LeastSquares { .. }));
        // The exact quadric through the points is the algebraic optimum: only rounding.
        assert!(
            (fit.ellipsoid.center - truth.center).norm() < 1e-9,
            "{fit:?}"
        );
        assert!(axes_error(&fit.ellipsoid, &truth) < 1e-9, "{fit:?}");
        assert!(shape_error(&fit.ellipsoid, &truth, 7) < 1e-9);
        assert!(
            fit.rms_residual < 1e-9 && fit.inflation < 1.0 + 1e-9,
            "{fit:?}"
        );
    }
}

/// With 1 cm noise per axis, 2000 points of a full view: the fit averages the noise, so
/// its errors are ≈ σ·√(9/N) ≈ 1 mm times the conditioning of the shape (measured: ≤ 4 mm
/// over these 50 cases); the tolerance σ = 1 cm keeps a margin of more than 2.
#[test]
fn noisy_full_views_are_recovered_within_the_noise() {
    let sigma = 0.01;
    let params = EllipsoidFitParams {
        enclose_points: false,
        ..Default::default()
    };
    let mut r = rng(2);
    for case in 0..50 {
        let truth = random_ellipsoid(&mut r, 0.5, 3.0);
        let points = surface_points(&truth, 2000, sigma, &mut r);
        let fit = fit_ellipsoid(&points, &params).expect("fits");
        assert!(matches!(fit.method, FitMethod::LeastSquares { .. }));
        assert!(
            (fit.ellipsoid.center - truth.center).norm() < sigma,
            "{case}: {fit:?}"
        );
        assert!(
            axes_error(&fit.ellipsoid, &truth) < sigma,
            "{case}: {fit:?}"
        );
        assert!(shape_error(&fit.ellipsoid, &truth, case) < sigma, "{case}");
        // The residual is the noise along the normal (σ of one axis).
        assert!((fit.rms_residual - sigma).abs() < 0.1 * sigma, "{fit:?}");
    }
}

#[test]
fn elongated_ellipsoids_need_and_get_a_larger_k() {
    // The thesis's single obstacle (semi-axes 5, 7, 2): k J − I² > 0 needs k > 6.05.
    let truth = Ellipsoid::axis_aligned(Vec3::new(5.0, 3.0, -3.0), Vec3::new(5.0, 7.0, 2.0))
        .expect("valid");
    let points = surface_points(&truth, 1000, 0.0, &mut rng(3));
    let fit = fit_ellipsoid(&points, &EllipsoidFitParams::default()).expect("fits");
    let FitMethod::LeastSquares { k } = fit.method else {
        panic!("{fit:?}");
    };
    assert!(k > 6.05, "k = {k}");
    assert!(axes_error(&fit.ellipsoid, &truth) < 1e-8, "{fit:?}");
}

#[test]
fn partial_views_give_a_sane_ellipsoid_holding_the_points() {
    let mut r = rng(4);
    for case in 0..40u64 {
        let truth = random_ellipsoid(&mut r, 0.3, 2.0);
        let camera = truth.center + unit(&mut r) * (truth.semi_axes.max() + 2.5);
        let sigma = if case.is_multiple_of(2) { 0.0 } else { 0.01 };
        let mut points = visible_points(&truth, 1000, &camera, &mut r);
        for p in &mut points {
            *p += gaussian(&mut r) * sigma;
        }
        let fit = fit_ellipsoid(&points, &EllipsoidFitParams::default()).expect("fits");
        assert_sane_and_enclosing(&fit, &points);
        assert!(
            !fit.ellipsoid.contains(&camera),
            "{case}: the camera is outside"
        );
        let extent = points
            .iter()
            .map(|p| (p - points.iter().sum::<Vec3>() / points.len() as f64).norm())
            .fold(0.0, f64::max);
        assert!(
            fit.ellipsoid.semi_axes.max() <= 4.0 * extent * 1.25,
            "{case}: {fit:?}"
        );
        if sigma == 0.0 {
            // Without noise even half a surface determines the quadric.
            assert!(
                shape_error(&fit.ellipsoid, &truth, case) < 1e-6,
                "{case}: {fit:?}"
            );
        } else {
            assert!(fit.rms_residual < 2.0 * sigma, "{case}: {fit:?}");
        }
    }
}

#[test]
fn a_depth_frame_of_the_visible_side_fits_the_obstacle() {
    let mut r = rng(5);
    let truth = random_ellipsoid(&mut r, 0.4, 1.5);
    let camera = truth.center + Vec3::new(-1.0, 0.3, 0.2).normalize() * 4.0;
    let points = depth_frame(&truth, &camera, 160, 120, 0.005, &mut r);
    assert_eq!(points.len(), 160 * 120);
    let fit = fit_ellipsoid(&points, &EllipsoidFitParams::default()).expect("fits");
    assert!(
        matches!(fit.method, FitMethod::LeastSquares { .. }),
        "{fit:?}"
    );
    assert_sane_and_enclosing(&fit, &points);
    assert!(fit.rms_residual < 0.01, "{fit:?}");
}

#[test]
fn a_wall_falls_back_to_the_enclosing_bound() {
    // A 4 m × 2 m wall patch, 1 cm noise: no sensible ellipsoid passes through it.
    let mut r = rng(6);
    let points: Vec<Vec3> = (0..2000)
        .map(|_| {
            Vec3::new(
                3.0 + 0.01 * gaussian(&mut r).x,
                r.random_range(-2.0..2.0),
                r.random_range(0.0..2.0),
            )
        })
        .collect();
    let fit = fit_ellipsoid(&points, &EllipsoidFitParams::default()).expect("bounds");
    assert_eq!(fit.method, FitMethod::MinimumVolumeBound);
    assert_sane_and_enclosing(&fit, &points);
    // Tight: the farthest point is on the surface.
    let worst = points
        .iter()
        .map(|p| fit.ellipsoid.implicit(p))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(worst > -1e-9, "{worst}");
    // Thin: the bound is about as thick as the noise, as wide as the wall.
    let axes = sorted(fit.ellipsoid.semi_axes);
    assert!(axes[0] < 0.1 && axes[2] > 2.0, "{axes:?}");
}

#[test]
fn the_bound_of_a_box_contains_it_and_is_near_minimal() {
    // MVEE of a cube's corners is the circumscribed sphere, radius √3 · half-edge.
    let mut points = Vec::new();
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { -1.0 } else { 1.0 },
            if i & 2 == 0 { -1.0 } else { 1.0 },
            if i & 4 == 0 { -1.0 } else { 1.0 },
        );
        points.push(c + Vec3::new(1.0, 2.0, 3.0));
    }
    points.push(Vec3::new(1.0, 2.0, 3.0)); // the centre: 9 points, on a pencil of quadrics
    let fit = fit_ellipsoid(&points, &EllipsoidFitParams::default()).expect("bounds");
    assert_eq!(fit.method, FitMethod::MinimumVolumeBound);
    assert_sane_and_enclosing(&fit, &points);
    assert!((fit.ellipsoid.center - Vec3::new(1.0, 2.0, 3.0)).norm() < 1e-3);
    for a in fit.ellipsoid.semi_axes.iter() {
        assert!((a - 3f64.sqrt()).abs() < 1e-3, "{fit:?}");
    }
}

#[test]
fn degenerate_inputs_are_errors() {
    let p = EllipsoidFitParams::default();
    let line: Vec<Vec3> = (0..50)
        .map(|k| Vec3::new(f64::from(k), 2.0 * f64::from(k), 1.0))
        .collect();
    assert!(matches!(
        fit_ellipsoid(&line, &p),
        Err(EllipsoidFitError::Degenerate { .. })
    ));
    let plane: Vec<Vec3> = (0..100)
        .map(|k| {
            Vec3::new(
                f64::from(k % 10),
                f64::from(k / 10),
                0.5 * f64::from(k % 10),
            )
        })
        .collect();
    assert!(matches!(
        fit_ellipsoid(&plane, &p),
        Err(EllipsoidFitError::Degenerate { .. })
    ));
    let same = vec![Vec3::new(1.0, 2.0, 3.0); 20];
    assert!(matches!(
        fit_ellipsoid(&same, &p),
        Err(EllipsoidFitError::Degenerate { .. })
    ));
    let few = surface_points(
        &Ellipsoid::axis_aligned(Vec3::zeros(), Vec3::repeat(1.0)).expect("valid"),
        8,
        0.0,
        &mut rng(7),
    );
    assert_eq!(
        fit_ellipsoid(&few, &p),
        Err(EllipsoidFitError::TooFewPoints {
            found: 8,
            needed: MIN_FIT_POINTS
        })
    );
    assert!(matches!(
        fit_ellipsoid(&[], &p),
        Err(EllipsoidFitError::TooFewPoints { found: 0, .. })
    ));
    let mut nan = surface_points(
        &Ellipsoid::axis_aligned(Vec3::zeros(), Vec3::repeat(1.0)).expect("valid"),
        50,
        0.0,
        &mut rng(8),
    );
    nan[17].y = f64::NAN;
    assert_eq!(
        fit_ellipsoid(&nan, &p),
        Err(EllipsoidFitError::NonFinite { index: 17 })
    );
    nan[17].y = f64::INFINITY;
    assert_eq!(
        fit_ellipsoid(&nan, &p),
        Err(EllipsoidFitError::NonFinite { index: 17 })
    );
    let bad = EllipsoidFitParams {
        max_inflation: 0.5,
        ..Default::default()
    };
    assert!(matches!(
        fit_ellipsoid(&nan, &bad),
        Err(EllipsoidFitError::Params(_))
    ));
}

/// Arbitrary clouds (random boxes, duplicates, tiny and huge scales): never a panic,
/// and any ellipsoid returned is finite and holds the points.
#[test]
fn arbitrary_clouds_never_panic_or_give_nan() {
    let mut r = rng(9);
    for case in 0..300 {
        let n = r.random_range(MIN_FIT_POINTS..60);
        let scale = 10f64.powi(r.random_range(-6..7));
        let offset = gaussian(&mut r) * 10f64.powi(r.random_range(0..9));
        let distinct = r.random_range(1..n);
        let base: Vec<Vec3> = (0..distinct)
            .map(|_| gaussian(&mut r) * scale + offset)
            .collect();
        let points: Vec<Vec3> = (0..n).map(|k| base[k % distinct]).collect();
        match fit_ellipsoid(&points, &EllipsoidFitParams::default()) {
            Ok(fit) => {
                let e = &fit.ellipsoid;
                assert!(
                    e.semi_axes.iter().all(|a| a.is_finite() && *a > 0.0),
                    "{case}"
                );
                // Relative rounding at the offset's magnitude.
                let slack = 1e-6 * (1.0 + offset.norm() / scale);
                for p in &points {
                    assert!(e.implicit(p) <= slack, "{case}: {fit:?} {}", e.implicit(p));
                }
            }
            Err(EllipsoidFitError::Degenerate { flatness }) => assert!(flatness.is_finite()),
            Err(other) => panic!("{case}: {other:?}"),
        }
    }
}
