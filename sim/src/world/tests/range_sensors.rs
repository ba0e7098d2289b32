//! The spinning lidar and the planar scanner against analytic geometry.

use std::f64::consts::PI;

use aviary_interfaces::math::{Pose, Quat, Vec3};

use super::{box_sdf, rng};
use crate::world::{
    Lidar, LidarError, LidarParams, ObstacleShape, PlanarScanner, PlanarScannerError,
    PlanarScannerParams, World,
};

/// f32 output: ~1e-7 relative per coordinate, at ranges below ~5 m.
const F32_TOL: f64 = 1e-6;

fn lidar(params: LidarParams) -> Lidar {
    Lidar::new(params).expect("valid params")
}

fn scanner(params: PlanarScannerParams) -> PlanarScanner {
    PlanarScanner::new(params).expect("valid params")
}

fn sphere_world(center: Vec3, radius: f64) -> World {
    World::new(vec![ObstacleShape::Sphere { center, radius }]).expect("valid")
}

/// A thin box whose face x = `x_face` faces the origin, 200 m × 200 m.
fn wall_world(x_face: f64) -> World {
    World::new(vec![ObstacleShape::Box {
        center: Vec3::new(x_face + 0.05, 0.0, 0.0),
        half_extents: Vec3::new(0.05, 100.0, 100.0),
        yaw: 0.0,
    }])
    .expect("valid")
}

/// The six 0.1 m thick walls (center, half extents) of a closed room of inner half
/// size `half` around `center`.
fn room_walls(center: Vec3, half: f64) -> Vec<(Vec3, Vec3)> {
    let t = 0.05;
    let mut walls = Vec::new();
    for axis in 0..3 {
        for side in [-1.0, 1.0] {
            let mut c = center;
            c[axis] += side * (half + t);
            let mut he = Vec3::repeat(half + 2.0 * t);
            he[axis] = t;
            walls.push((c, he));
        }
    }
    walls
}

fn room_world(walls: &[(Vec3, Vec3)]) -> World {
    World::new(
        walls
            .iter()
            .map(|&(center, half_extents)| ObstacleShape::Box {
                center,
                half_extents,
                yaw: 0.0,
            })
            .collect(),
    )
    .expect("valid")
}

fn vec(p: &[f32; 3]) -> Vec3 {
    Vec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

fn to_world(pose: &Pose, p: &[f32; 3]) -> Vec3 {
    pose * vec(p) + pose.translation.vector
}

fn range(p: &[f32; 3]) -> f64 {
    vec(p).norm()
}

fn bearing(p: &[f32; 3]) -> f64 {
    (p[1] as f64).atan2(p[0] as f64)
}

fn elevation(p: &[f32; 3]) -> f64 {
    let q = vec(p);
    q.z.atan2(q.xy().norm())
}

/// A sensor pose at `position` with the given roll, pitch, yaw [rad].
fn pose(position: Vec3, roll: f64, pitch: f64, yaw: f64) -> Pose {
    Pose::from_parts(position.into(), Quat::from_euler_angles(roll, pitch, yaw))
}

/// Sample standard deviation and mean.
fn mean_std(errors: &[f64]) -> (f64, f64) {
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    let var = errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn lidar_points_lie_on_the_sphere() {
    let l = lidar(LidarParams {
        channels: 32,
        v_fov_min_deg: -30.0,
        v_fov_max_deg: 30.0,
        horizontal_samples: 720,
        ..Default::default()
    });
    let (center, r) = (Vec3::new(1.0, 2.0, 3.0), 1.2);
    let pose = pose(center + Vec3::new(-2.5, 1.0, 0.3), 0.1, -0.2, 0.7);
    let mut out = Vec::new();
    l.capture(&sphere_world(center, r), &pose, &mut rng(0), &mut out);
    assert!(out.len() > 100, "{} points", out.len());
    assert!(out.len() < l.max_points() / 2, "{} points", out.len());
    for p in &out {
        let on = (to_world(&pose, p) - center).norm() - r;
        assert!(on.abs() < F32_TOL, "point {on} m off the sphere");
    }
}

#[test]
fn scanner_points_lie_on_the_sphere_in_the_horizontal_plane() {
    let s = scanner(PlanarScannerParams {
        rays: 721,
        ..Default::default()
    });
    // A unicycle at heading θ, the sphere 3 m ahead, its centre 0.4 m below the plane.
    let theta: f64 = 2.0;
    let (center, r) = (Vec3::new(-1.0, 4.0, 2.0), 1.0);
    let position =
        center - Vec3::new(theta.cos(), theta.sin(), 0.0) * 3.0 + Vec3::new(0.0, 0.0, 0.4);
    let pose = pose(position, 0.0, 0.0, theta);
    let mut out = Vec::new();
    s.capture(&sphere_world(center, r), &pose, &mut rng(0), &mut out);
    assert!(out.len() > 50, "{} points", out.len());
    for p in &out {
        assert_eq!(p[2], 0.0, "off the scan plane");
        let w = to_world(&pose, p);
        assert!((w.z - position.z).abs() < F32_TOL, "world z {}", w.z);
        let on = (w - center).norm() - r;
        assert!(on.abs() < F32_TOL, "point {on} m off the sphere");
    }
    // The ray at bearing 0 (ray 360) passes 0.4 m from the centre: its range is exact.
    let ahead = out.iter().find(|p| p[1] == 0.0).expect("heading ray");
    let expected = 3.0 - (r * r - 0.4f64 * 0.4).sqrt();
    assert!((range(ahead) - expected).abs() < F32_TOL);
}

#[test]
fn scanner_sees_nothing_behind_its_field_of_view() {
    let a0 = 60.0;
    let s = scanner(PlanarScannerParams {
        half_fov_deg: a0,
        rays: 241,
        ..Default::default()
    });
    let pose = pose(Vec3::new(0.5, -1.0, 1.0), 0.0, 0.0, 0.3);
    let at = |bearing_deg: f64, dist: f64| {
        let b = 0.3 + bearing_deg.to_radians();
        pose.translation.vector + Vec3::new(b.cos(), b.sin(), 0.0) * dist
    };
    let mut out = Vec::new();
    // Behind: bearing 180°, the sphere spans ±30° about it.
    s.capture(
        &sphere_world(at(180.0, 2.0), 1.0),
        &pose,
        &mut rng(0),
        &mut out,
    );
    assert!(out.is_empty(), "{} points from behind", out.len());
    // In front.
    s.capture(
        &sphere_world(at(10.0, 3.0), 1.0),
        &pose,
        &mut rng(0),
        &mut out,
    );
    assert!(out.len() > 20, "{} points", out.len());
    // Straddling the FOV edge (bearing 70°, spanning about ±19.5°): only the part
    // inside ±α0 is seen.
    let mut edge = Vec::new();
    s.capture(
        &sphere_world(at(70.0, 3.0), 1.0),
        &pose,
        &mut rng(0),
        &mut edge,
    );
    assert!(edge.len() > 5, "{} points", edge.len());
    let limit = a0.to_radians() + 1e-6;
    for p in out.iter().chain(&edge) {
        assert!(bearing(p).abs() <= limit, "bearing {}", bearing(p));
    }
    let widest = edge.iter().map(bearing).fold(f64::NEG_INFINITY, f64::max);
    assert!((widest - a0.to_radians()).abs() < 1e-6, "edge ray {widest}");
}

#[test]
fn scanner_bearings_span_the_field_of_view() {
    let s = scanner(PlanarScannerParams::default());
    let b = s.bearings();
    assert_eq!(b.len(), 181);
    assert_eq!(s.max_points(), 181);
    assert!((b[0] + PI / 2.0).abs() < 1e-12 && (b[180] - PI / 2.0).abs() < 1e-12);
    assert!((b[1] - b[0] - 1f64.to_radians()).abs() < 1e-12);
    // A full circle does not repeat ±π; one ray looks ahead.
    let full = scanner(PlanarScannerParams {
        half_fov_deg: 180.0,
        rays: 360,
        ..Default::default()
    });
    assert!((full.bearings()[0] + PI).abs() < 1e-12);
    assert!((full.bearings()[359] - (PI - 1f64.to_radians())).abs() < 1e-12);
    let one = scanner(PlanarScannerParams {
        rays: 1,
        ..Default::default()
    });
    assert_eq!(one.bearings(), &[0.0]);
}

#[test]
fn lidar_covers_every_direction_of_a_closed_room() {
    let params = LidarParams::default();
    let l = lidar(params);
    let (room, half) = (Vec3::new(2.0, -3.0, 1.0), 4.0);
    let walls = room_walls(room, half);
    let world = room_world(&walls);
    let pose = pose(room + Vec3::new(0.7, -0.4, 0.2), 0.2, 0.1, -1.0);
    let mut out = Vec::new();
    l.capture(&world, &pose, &mut rng(0), &mut out);
    // Every ray hits a wall (at most √3·4.7 m < range_max).
    assert_eq!(out.len(), l.max_points());
    let h = params.horizontal_samples as usize;
    let step = 2.0 * PI / h as f64;
    let mut seen = vec![0u32; h];
    let (lo, hi) = (
        params.v_fov_min_deg.to_radians(),
        params.v_fov_max_deg.to_radians(),
    );
    for p in &out {
        let e = elevation(p);
        assert!(e >= lo - 1e-6 && e <= hi + 1e-6, "elevation {e}");
        let beam = l.elevations().iter().any(|b| (b - e).abs() < 1e-6);
        assert!(beam, "elevation {e} is no beam's");
        let k = (bearing(p).rem_euclid(2.0 * PI) / step).round() as usize % h;
        seen[k] += 1;
        let w = to_world(&pose, p);
        let on = walls
            .iter()
            .map(|(c, he)| box_sdf(w, *c, *he, 0.0))
            .fold(f64::INFINITY, f64::min);
        assert!(on.abs() < F32_TOL, "point {on} m off every wall");
    }
    assert!(
        seen.iter().all(|&n| n == params.channels),
        "azimuth bins {seen:?}"
    );
    // 16 beams from −15° to +15°: 2° apart.
    assert!((l.elevations()[1] - l.elevations()[0] - 2f64.to_radians()).abs() < 1e-12);
}

#[test]
fn lidar_elevations_stay_in_the_vertical_fov() {
    // Asymmetric FOV, sensor pitched: the room is hit at the sensor's own elevations.
    let params = LidarParams {
        channels: 7,
        v_fov_min_deg: -40.0,
        v_fov_max_deg: 5.0,
        horizontal_samples: 90,
        ..Default::default()
    };
    let l = lidar(params);
    let walls = room_walls(Vec3::zeros(), 3.0);
    let pose = pose(Vec3::new(0.5, 0.5, 0.5), 0.0, 0.6, 0.0);
    let mut out = Vec::new();
    l.capture(&room_world(&walls), &pose, &mut rng(0), &mut out);
    assert_eq!(out.len(), l.max_points());
    let (lo, hi) = (-40f64.to_radians(), 5f64.to_radians());
    let elevations: Vec<f64> = out.iter().map(elevation).collect();
    assert!(elevations
        .iter()
        .all(|e| *e >= lo - 1e-6 && *e <= hi + 1e-6));
    let min = elevations.iter().copied().fold(f64::INFINITY, f64::min);
    let max = elevations.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (min - lo).abs() < 1e-6 && (max - hi).abs() < 1e-6,
        "{min} {max}"
    );
}

#[test]
fn no_points_beyond_range_max() {
    let walls = room_walls(Vec3::zeros(), 4.0);
    let world = room_world(&walls);
    // Off-centre: walls from 1 m to 7 m away.
    let pose = pose(Vec3::new(3.0, -2.0, 0.0), 0.0, 0.0, 0.4);
    let (range_min, range_max) = (1.5, 3.0);
    let mut out = Vec::new();
    for noise_std in [0.0, 0.3] {
        let l = lidar(LidarParams {
            range_min,
            range_max,
            noise_std,
            ..Default::default()
        });
        out.clear();
        l.capture(&world, &pose, &mut rng(1), &mut out);
        assert!(
            out.len() > 100 && out.len() < l.max_points(),
            "{}",
            out.len()
        );
        let s = scanner(PlanarScannerParams {
            half_fov_deg: 180.0,
            rays: 720,
            range_min,
            range_max,
            noise_std,
        });
        let lidar_points = out.len();
        s.capture(&world, &pose, &mut rng(2), &mut out);
        let scan = out.len() - lidar_points;
        assert!(scan > 10 && scan < s.max_points(), "{scan}");
        for p in &out {
            let r = range(p);
            // f32 rounding of the coordinates: 1e-6 relative.
            assert!(r <= range_max * (1.0 + 1e-6), "range {r}");
            assert!(r >= range_min * (1.0 - 1e-6), "range {r}");
        }
    }
    // Nothing within range at all: nothing.
    let far = lidar(LidarParams {
        range_max: 0.5,
        ..Default::default()
    });
    out.clear();
    far.capture(&world, &Pose::identity(), &mut rng(0), &mut out);
    assert!(out.is_empty());
}

#[test]
fn inside_a_solid_there_are_no_returns() {
    let world = sphere_world(Vec3::zeros(), 2.0);
    let mut out = Vec::new();
    let zero_min = LidarParams {
        range_min: 0.0,
        noise_std: 0.1,
        ..Default::default()
    };
    lidar(zero_min).capture(&world, &Pose::identity(), &mut rng(0), &mut out);
    scanner(PlanarScannerParams {
        range_min: 0.0,
        ..Default::default()
    })
    .capture(&world, &Pose::identity(), &mut rng(0), &mut out);
    assert!(out.is_empty(), "{} points", out.len());
}

#[test]
fn range_noise_has_the_configured_std() {
    let noise_std = 0.05;
    let wall = 4.0;
    let world = wall_world(wall);
    let mut rng = rng(42);
    let mut out = Vec::new();
    // Lidar: the rays with a forward component hit the wall at range wall / d.x.
    let l = lidar(LidarParams {
        noise_std,
        ..Default::default()
    });
    let mut errors = Vec::new();
    for _ in 0..4 {
        out.clear();
        l.capture(&world, &Pose::identity(), &mut rng, &mut out);
        assert!(out.len() > 2000, "{}", out.len());
        for p in &out {
            let d = vec(p) / range(p);
            // Rays whose exact range is near range_max lose their far noisy samples:
            // only those well within range are unbiased.
            let exact = wall / d.x;
            if exact < l.params().range_max - 10.0 * noise_std {
                errors.push(range(p) - exact);
            }
        }
    }
    let (mean, std) = mean_std(&errors);
    let n = errors.len() as f64;
    assert!(mean.abs() < 4.0 * noise_std / n.sqrt(), "lidar mean {mean}");
    assert!((std / noise_std - 1.0).abs() < 0.05, "lidar std {std}");
    // Planar scanner: every ray of ±60° hits, at wall / cos β ≤ 8 m.
    let s = scanner(PlanarScannerParams {
        half_fov_deg: 60.0,
        rays: 1001,
        range_max: 10.0,
        noise_std,
        ..Default::default()
    });
    errors.clear();
    for _ in 0..10 {
        out.clear();
        s.capture(&world, &Pose::identity(), &mut rng, &mut out);
        assert_eq!(out.len(), s.max_points());
        for (p, d) in out.iter().zip(s.ray_dirs()) {
            errors.push(range(p) - wall / d.x);
        }
    }
    let (mean, std) = mean_std(&errors);
    let n = errors.len() as f64;
    assert!(
        mean.abs() < 4.0 * noise_std / n.sqrt(),
        "scanner mean {mean}"
    );
    assert!((std / noise_std - 1.0).abs() < 0.05, "scanner std {std}");
}

#[test]
fn capture_is_deterministic_given_the_rng() {
    let world = wall_world(2.0);
    let l = lidar(LidarParams {
        noise_std: 0.02,
        ..Default::default()
    });
    let s = scanner(PlanarScannerParams {
        noise_std: 0.02,
        ..Default::default()
    });
    let shot = |seed| {
        let mut out = Vec::new();
        l.capture(&world, &Pose::identity(), &mut rng(seed), &mut out);
        s.capture(&world, &Pose::identity(), &mut rng(seed), &mut out);
        out
    };
    assert_eq!(shot(9), shot(9));
    assert_ne!(shot(9), shot(10));
}

#[test]
fn lidar_validate_names_the_field() {
    let field = |p: LidarParams| match p.validate() {
        Err(LidarError::Count { field, .. }) | Err(LidarError::Invalid { field, .. }) => field,
        other => panic!("{p:?} gave {other:?}"),
    };
    let d = LidarParams::default();
    assert_eq!(d.validate(), Ok(()));
    let with = |f: fn(&mut LidarParams)| {
        let mut p = d;
        f(&mut p);
        p
    };
    let cases: Vec<(LidarParams, &str)> = vec![
        (with(|p| p.channels = 0), "channels"),
        (with(|p| p.channels = 257), "channels"),
        (with(|p| p.horizontal_samples = 0), "horizontal_samples"),
        (
            with(|p| p.horizontal_samples = 36_001),
            "horizontal_samples",
        ),
        (with(|p| p.v_fov_min_deg = f64::NAN), "v_fov_min_deg"),
        (with(|p| p.v_fov_min_deg = -91.0), "v_fov_min_deg"),
        (with(|p| p.v_fov_max_deg = f64::NAN), "v_fov_max_deg"),
        (with(|p| p.v_fov_max_deg = f64::INFINITY), "v_fov_max_deg"),
        (with(|p| p.v_fov_max_deg = -20.0), "v_fov_max_deg"),
        // Equal limits only for one channel.
        (with(|p| p.v_fov_max_deg = -15.0), "v_fov_max_deg"),
        (with(|p| p.range_min = f64::NAN), "range_min"),
        (with(|p| p.range_min = -0.1), "range_min"),
        (
            with(|p| {
                p.range_min = 5.0;
                p.range_max = 1.0;
            }),
            "range_max",
        ),
        (with(|p| p.range_max = f64::INFINITY), "range_max"),
        (with(|p| p.noise_std = f64::NAN), "noise_std"),
        (with(|p| p.noise_std = -0.01), "noise_std"),
    ];
    for (p, expected) in cases {
        assert_eq!(field(p), expected, "{p:?}");
        assert!(Lidar::new(p).is_err());
    }
    // One channel may have a zero-width fov (a single ring).
    let ring = LidarParams {
        channels: 1,
        v_fov_min_deg: 3.0,
        v_fov_max_deg: 3.0,
        ..d
    };
    assert_eq!(ring.validate(), Ok(()));
    assert_eq!(lidar(ring).elevations(), &[3f64.to_radians()]);
    let msg = LidarParams { channels: 0, ..d }
        .validate()
        .map_err(|e| e.to_string());
    assert_eq!(msg, Err("channels = 0 is invalid: expected 1..=256".into()));
}

#[test]
fn scanner_validate_names_the_field() {
    let field = |p: PlanarScannerParams| match p.validate() {
        Err(PlanarScannerError::Count { field, .. })
        | Err(PlanarScannerError::Invalid { field, .. }) => field,
        other => panic!("{p:?} gave {other:?}"),
    };
    let d = PlanarScannerParams::default();
    assert_eq!(d.validate(), Ok(()));
    let with = |f: fn(&mut PlanarScannerParams)| {
        let mut p = d;
        f(&mut p);
        p
    };
    let cases: Vec<(PlanarScannerParams, &str)> = vec![
        (with(|p| p.rays = 0), "rays"),
        (with(|p| p.rays = 36_001), "rays"),
        (with(|p| p.half_fov_deg = f64::NAN), "half_fov_deg"),
        (with(|p| p.half_fov_deg = 0.0), "half_fov_deg"),
        (with(|p| p.half_fov_deg = 180.5), "half_fov_deg"),
        (with(|p| p.half_fov_deg = f64::INFINITY), "half_fov_deg"),
        (with(|p| p.range_min = f64::NAN), "range_min"),
        (with(|p| p.range_min = 6.0), "range_max"),
        (with(|p| p.range_max = f64::NAN), "range_max"),
        (with(|p| p.noise_std = f64::INFINITY), "noise_std"),
        (with(|p| p.noise_std = -1.0), "noise_std"),
    ];
    for (p, expected) in cases {
        assert_eq!(field(p), expected, "{p:?}");
        assert!(PlanarScanner::new(p).is_err());
    }
}
