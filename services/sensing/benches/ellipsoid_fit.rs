//! Thesis ch. 4 perception benchmark: the obstacle ellipsoid and `T_i` from a depth
//! frame, each with a baseline in the same run.
//!
//! Input: a 160 × 120 depth frame (19 200 points, every pixel a hit, 5 mm range noise)
//! of the visible side of one rotated ellipsoid (semi-axes 0.6, 1.0, 0.4 m, centre
//! 4 m ahead), from `tests/cases/ellipsoids.rs`.
//!
//! - `ellipsoid_fit/li_griffiths`: [`fit_ellipsoid`] with the default parameters (the
//!   ellipsoid-specific least-squares fit over the `k` ladder, quality pass, enclosing
//!   scale). `ellipsoid_fit/mvee_fallback`: the same call forced to reject the fit
//!   (`max_inflation = 1`), so it also runs the minimum-volume bound.
//!   `ellipsoid_fit/plain_quadric_baseline`: an unconstrained least-squares quadric
//!   (scatter matrix, smallest eigenvector, centre), which may not be an ellipsoid.
//! - `clustering/grid_union_find`: [`cluster_points`] on the frame (default 0.2 m link).
//!   `clustering/all_pairs_baseline`: union–find over all n²/2 pairs.
//! - `tangent/solve`: [`tangent_direction`] from the camera with the heading at the
//!   centre. `tangent/dense_circle_3600_baseline`: the best of 3600 evenly spaced
//!   contact-circle points (0.1° steps, cosine within ≈ 1e-6 of the optimum).
//!
//! ```sh
//! cargo bench -p aviary-sensing --bench ellipsoid_fit -- --warm-up-time 1 --measurement-time 3
//! cargo bench -p aviary-sensing --bench ellipsoid_fit -- --test   # smoke: each once
//! ```

use std::f64::consts::TAU;
use std::hint::black_box;

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::{Mat3, Rot3, Vec3};
use aviary_interfaces::nalgebra::{SMatrix, SVector, SymmetricEigen};
use aviary_sensing::{
    cluster_points, fit_ellipsoid, tangent_direction, ClusterParams, ContactCircle,
    EllipsoidFitParams,
};
use criterion::{criterion_group, criterion_main, Criterion};

#[path = "../tests/cases/ellipsoids.rs"]
mod ellipsoids;

struct Scene {
    ellipsoid: Ellipsoid,
    camera: Vec3,
    cloud: Vec<Vec3>,
}

fn scene() -> Scene {
    let ellipsoid = Ellipsoid::new(
        Vec3::new(4.0, 0.0, 1.0),
        Vec3::new(0.6, 1.0, 0.4),
        Rot3::from_euler_angles(0.2, -0.3, 0.5),
    )
    .expect("valid");
    let camera = Vec3::new(0.0, 0.3, 1.2);
    let mut rng = ellipsoids::rng(42);
    let cloud = ellipsoids::depth_frame(&ellipsoid, &camera, 160, 120, 0.005, &mut rng);
    assert_eq!(cloud.len(), 160 * 120);
    Scene {
        ellipsoid,
        camera,
        cloud,
    }
}

/// Baseline: unconstrained algebraic quadric fit, `min ‖Dv‖` s.t. `‖v‖ = 1`.
fn plain_quadric(points: &[Vec3]) -> Option<Vec3> {
    let n = points.len() as f64;
    let mean = points.iter().sum::<Vec3>() / n;
    let scale = (points
        .iter()
        .map(|p| (p - mean).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt();
    let mut s = SMatrix::<f64, 10, 10>::zeros();
    for p in points {
        let q = (p - mean) / scale;
        let d = SVector::<f64, 10>::from_column_slice(&[
            q.x * q.x,
            q.y * q.y,
            q.z * q.z,
            2.0 * q.y * q.z,
            2.0 * q.x * q.z,
            2.0 * q.x * q.y,
            2.0 * q.x,
            2.0 * q.y,
            2.0 * q.z,
            1.0,
        ]);
        s += d * d.transpose();
    }
    let eig = SymmetricEigen::try_new(s, f64::EPSILON, 10_000)?;
    let v = eig.eigenvectors.column(eig.eigenvalues.imin());
    let a = Mat3::new(v[0], v[5], v[4], v[5], v[1], v[3], v[4], v[3], v[2]);
    let centre = -(a.try_inverse()? * Vec3::new(v[6], v[7], v[8]));
    Some(mean + centre * scale)
}

/// Baseline: union–find over all pairs; returns the number of clusters.
fn all_pairs_clusters(points: &[Vec3], link: f64) -> usize {
    let mut parent: Vec<usize> = (0..points.len()).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let link2 = link * link;
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            if (points[i] - points[j]).norm_squared() <= link2 {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                parent[a] = b;
            }
        }
    }
    (0..points.len())
        .filter(|&i| find(&mut parent, i) == i)
        .count()
}

fn benches(c: &mut Criterion) {
    let sc = scene();
    let heading = (sc.ellipsoid.center - sc.camera).normalize();
    let fit = fit_ellipsoid(&sc.cloud, &EllipsoidFitParams::default()).expect("fits");
    eprintln!(
        "ellipsoid_fit bench: {} points, {:?}, rms residual {:.4} m, inflation {:.4}, \
         centre error {:.4} m",
        sc.cloud.len(),
        fit.method,
        fit.rms_residual,
        fit.inflation,
        (fit.ellipsoid.center - sc.ellipsoid.center).norm()
    );

    let mut g = c.benchmark_group("ellipsoid_fit");
    let params = EllipsoidFitParams::default();
    g.bench_function("li_griffiths", |b| {
        b.iter(|| fit_ellipsoid(black_box(&sc.cloud), &params))
    });
    let forced = EllipsoidFitParams {
        max_inflation: 1.0,
        ..Default::default()
    };
    g.bench_function("mvee_fallback", |b| {
        b.iter(|| fit_ellipsoid(black_box(&sc.cloud), &forced))
    });
    g.bench_function("plain_quadric_baseline", |b| {
        b.iter(|| plain_quadric(black_box(&sc.cloud)))
    });
    g.finish();

    let mut g = c.benchmark_group("clustering");
    let cp = ClusterParams::default();
    g.bench_function("grid_union_find", |b| {
        b.iter(|| cluster_points(black_box(&sc.cloud), &cp))
    });
    g.sample_size(10);
    g.bench_function("all_pairs_baseline", |b| {
        b.iter(|| all_pairs_clusters(black_box(&sc.cloud), cp.link_distance))
    });
    g.finish();

    let mut g = c.benchmark_group("tangent");
    let e = fit.ellipsoid;
    g.bench_function("solve", |b| {
        b.iter(|| tangent_direction(black_box(&e), black_box(&sc.camera), &heading))
    });
    g.bench_function("dense_circle_3600_baseline", |b| {
        b.iter(|| {
            let circle = ContactCircle::new(black_box(&e), black_box(&sc.camera), &heading)
                .expect("outside");
            (0..3600)
                .map(|k| circle.tangent(TAU * f64::from(k) / 3600.0, &heading).cosine)
                .fold(f64::NEG_INFINITY, f64::max)
        })
    });
    g.finish();
}

criterion_group!(ellipsoid_fit, benches);
criterion_main!(ellipsoid_fit);
