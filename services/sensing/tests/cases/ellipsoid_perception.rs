//! The `ellipsoids` pipeline (thesis ch. 4) end to end, as the sensing process steps it:
//! sensor-frame clouds of known ellipsoids' visible sides → `Obstacles` + `Perception`.
//! Fit against the truth, stable ids, `d_i`, `ḋ_i`, tangency of `T_i` (h₁ = h₂ = 0 of
//! eq. equ:ch4:optProblem), random `T_i` per seed, two obstacles, the message order,
//! non-finite input, the registry's checks on scenario text, and the chapter-5 pipeline
//! staying exactly `perceive`.

use aviary_interfaces::geometry::Ellipsoid;
use aviary_interfaces::math::{Pose, Quat, Rot3, Vec3};
use aviary_interfaces::msgs::{
    frame_id, FittedEllipsoid, Header, Obstacles, Perception as PerceptionMsg,
    OBSTACLES_HEADING_INTERSECTS,
};
use aviary_interfaces::nalgebra::Quaternion;
use aviary_interfaces::scenario::{Scenario, ScenarioError};
use aviary_sensing::pipelines::{self, ELLIPSOIDS, NEAREST_OBSTACLE};
use aviary_sensing::{
    perceive, perception_message, vehicle_heading, CloudInput, EllipsoidsConfig,
    EllipsoidsPipeline, FrameInput, NearestObstaclePipeline, Pipeline, SensingParams, SensingState,
    TangentChoice,
};
use rand_pcg::Pcg64;

use super::ellipsoids::{gaussian, rng, surface_points, visible_points};

/// Range noise of the synthetic clouds [m] (a D435 at 2–5 m: a few mm).
const SIGMA: f64 = 0.005;

/// The obstacle ahead: 1.2 × 1.8 × 1.0 m, yawed 30° and pitched 10°, centre 5 m ahead.
fn truth() -> Ellipsoid {
    let rotation = Rot3::from_euler_angles(0.0, 10f64.to_radians(), 30f64.to_radians());
    Ellipsoid::new(Vec3::new(5.0, 0.3, 2.2), Vec3::new(0.6, 0.9, 0.5), rotation).expect("valid")
}

/// `n` noisy points of the side of `e` visible from `camera`.
fn seen(e: &Ellipsoid, camera: &Vec3, n: usize, r: &mut Pcg64) -> Vec<Vec3> {
    visible_points(e, n, camera, r)
        .into_iter()
        .map(|p| p + gaussian(r) * SIGMA)
        .collect()
}

/// World points → the sensor frame of a camera at `camera` looking along world x.
fn sensor_frame(points: &[Vec3], camera: &Vec3) -> Vec<[f32; 3]> {
    points
        .iter()
        .map(|p| {
            let q = p - camera;
            [q.x as f32, q.y as f32, q.z as f32]
        })
        .collect()
}

fn pose_at(camera: &Vec3) -> Pose {
    Pose::from_parts((*camera).into(), Quat::identity())
}

/// The input of one cloud taken at `position` (vehicle = sensor), flying along x at
/// `speed` with body x = world x.
fn frame<'a>(points: &'a [[f32; 3]], position: Vec3, speed: f64, stamp: f64) -> FrameInput<'a> {
    FrameInput {
        cloud: CloudInput {
            points,
            sensor_pose: pose_at(&position),
            vehicle_position: position,
            vehicle_velocity: Vec3::x() * speed,
            goal: Vec3::new(12.0, 0.0, 2.0),
            stamp,
        },
        attitude: Some(Quat::identity()),
    }
}

fn pipeline(config: EllipsoidsConfig) -> EllipsoidsPipeline {
    config.check().expect("valid config");
    EllipsoidsPipeline::new(&config, 0).expect("valid")
}

fn ellipsoid_of(f: &FittedEllipsoid) -> Ellipsoid {
    let [w, x, y, z] = f.orientation;
    let q = Quat::from_quaternion(Quaternion::new(w, x, y, z));
    Ellipsoid::new(f.center.into(), f.semi_axes.into(), q.to_rotation_matrix()).expect("valid")
}

fn sorted(v: Vec3) -> [f64; 3] {
    let mut a = [v.x, v.y, v.z];
    a.sort_by(f64::total_cmp);
    a
}

/// Largest |signed distance| to `fit` of points on the true surface [m].
fn shape_error(fit: &Ellipsoid, truth: &Ellipsoid) -> f64 {
    surface_points(truth, 300, 0.0, &mut rng(99))
        .iter()
        .map(|p| fit.signed_distance(p).abs())
        .fold(0.0, f64::max)
}

/// The line `s + t·T`: `min_t (h₁ + 1)` along it (in the ellipsoid's normalised frame
/// `|q₀ + t w|²`, minimum `|q₀|² − (q₀·w)²/|w|²`) and the minimising `t`. `T` is
/// tangent to `e` iff the minimum is 1 (then the minimiser is the touching point: h₁ = 0
/// there, and h₂ = ∇h₁·(P − s) = 0 because q·w = 0 at the minimum).
fn line_minimum(e: &Ellipsoid, s: &Vec3, t: &Vec3) -> (f64, f64) {
    let q0 = e.to_local(s).component_div(&e.semi_axes);
    let w = e
        .rotation
        .inverse_transform_vector(t)
        .component_div(&e.semi_axes);
    let t_star = -q0.dot(&w) / w.norm_squared();
    ((q0 + w * t_star).norm_squared(), t_star)
}

/// `T_i` of `msg` is unit and tangent to the nearest fitted ellipsoid from `s`, touching
/// in front of the vehicle; h₁ and h₂ (scaled to the sine of the angle between `T_i`
/// and the tangent plane) vanish at the touching point.
fn assert_tangent(msg: &Obstacles, s: &Vec3) {
    let t = Vec3::from(msg.tangent);
    assert!((t.norm() - 1.0).abs() < 1e-9, "|T_i| = {}", t.norm());
    let e = ellipsoid_of(&msg.ellipsoids[0]);
    let (m, t_star) = line_minimum(&e, s, &t);
    // The lib solves on the same ellipsoid (up to the quaternion round trip, ~1e-15).
    assert!((m - 1.0).abs() < 1e-6, "min h1 + 1 along the line = {m}");
    assert!(t_star > 0.0, "touches behind the vehicle: t = {t_star}");
    let p = s + t * t_star;
    assert!(e.implicit(&p).abs() < 1e-6, "h1 = {}", e.implicit(&p));
    let g = e.gradient(&p);
    let h2 = g.dot(&(p - s)) / (g.norm() * (p - s).norm());
    assert!(h2.abs() < 1e-6, "h2 = {h2}");
}

fn assert_no_nan(p: &PerceptionMsg, o: &Obstacles) {
    let mut values = vec![p.distance, p.distance_rate, o.distance, o.distance_rate];
    values.extend(p.nearest_point.iter().chain(&p.safe_direction));
    values.extend(o.nearest_point.iter().chain(&o.tangent).chain(&o.heading));
    for e in &o.ellipsoids {
        values.extend(e.center.iter().chain(&e.semi_axes).chain(&e.orientation));
    }
    assert!(values.iter().all(|x| !x.is_nan()), "{p:?} {o:?}");
    // Only "no obstacle" values may be infinite.
    if o.has_obstacle() {
        assert!(values.iter().all(|x| x.is_finite()), "{p:?} {o:?}");
    }
    assert!((Vec3::from(o.heading).norm() - 1.0).abs() < 1e-9);
}

/// Both messages of one step, as the process stamps them.
fn step(pipe: &mut dyn Pipeline, input: &FrameInput, k: u64) -> (PerceptionMsg, Obstacles) {
    let out = pipe.process(input);
    let header = Header::new(0, k, k * 100_000_000, frame_id::WORLD);
    let mut o = out
        .obstacles
        .expect("the ellipsoids pipeline publishes obstacles");
    o.header = header;
    let p = perception_message(&out.perception, header);
    assert_no_nan(&p, &o);
    (p, o)
}

/// Approaching the obstacle at 1 m/s, one 800-point cloud of its visible side every
/// 0.1 s. Tolerances: the least-squares fit of the whole visible side with σ = 5 mm
/// noise is within ≈ 1.5 cm of the truth (README, chapter 4, item 3); scaling it to
/// enclose the noisy points grows it by the largest outward excursion of 800 normal
/// samples, ≈ 3.4σ ≈ 1.7 cm, which also shrinks `d_i` (the true distance is to the true
/// surface). So semi-axes and `d_i` within 4 cm (measured ≤ 2.6 cm), the centre within
/// 3 cm (scaling keeps it; measured ≤ 1.7 cm), the whole surface including the unseen
/// back within 5 cm (measured ≤ 3.4 cm).
#[test]
fn approaching_an_ellipsoid_fits_it_tracks_it_and_gives_d_and_a_tangent() {
    let e = truth();
    let mut r = rng(1);
    let mut pipe = pipeline(EllipsoidsConfig::default());
    for k in 0..12u64 {
        let position = Vec3::new(0.1 * k as f64, 0.0, 2.0);
        let cloud = sensor_frame(&seen(&e, &position, 800, &mut r), &position);
        let (p, o) = step(&mut pipe, &frame(&cloud, position, 1.0, 0.1 * k as f64), k);

        assert_eq!(o.count, 1, "frame {k}: {o:?}");
        assert_eq!(o.nearest, 0, "frame {k}: the id stays 0");
        assert_eq!(o.ellipsoids[0].id, 0);
        assert_eq!(o.cloud_points, 800);
        // Remembered points, one per 5 cm voxel: 800 random points share some.
        assert!(o.ellipsoids[0].points > 500, "{:?}", o.ellipsoids[0]);

        let fit = ellipsoid_of(&o.ellipsoids[0]);
        assert!((fit.center - e.center).norm() < 0.03, "frame {k}: {fit:?}");
        let (a, b) = (sorted(fit.semi_axes), sorted(e.semi_axes));
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 0.04, "frame {k}: axes {a:?} vs {b:?}");
        }
        assert!(shape_error(&fit, &e) < 0.05, "frame {k}");

        let d_true = e.signed_distance(&position);
        assert!(
            (o.distance - d_true).abs() < 0.04,
            "{} vs {d_true}",
            o.distance
        );
        assert!(
            o.distance <= d_true + 0.005,
            "the enclosing fit is not farther"
        );
        let near = Vec3::from(o.nearest_point);
        assert!(fit.implicit(&near).abs() < 1e-6, "nearest point on the fit");
        assert!(((near - position).norm() - o.distance).abs() < 1e-6);
        // ḋ_i: the true rate of the true distance (≈ −0.99 m/s, flying almost straight
        // at it), once the 0.05 s filter has settled (frame 0 restarts from zero
        // velocity, each 0.1 s frame closes 2/3 of the gap: < 4 % left at frame 3); the
        // fit's d jitters by ≈ 5 mm per frame, ≈ 0.05 m/s in the difference.
        let rate_true = {
            let next = position + Vec3::x() * 1e-4;
            (e.signed_distance(&next) - d_true) / 1e-4
        };
        if k >= 3 {
            assert!(
                (o.distance_rate - rate_true).abs() < 0.12,
                "frame {k}: ḋ = {}",
                o.distance_rate
            );
        }

        assert_tangent(&o, &position);
        assert_eq!(Vec3::from(o.heading), Vec3::x());
        // The heading ray from x = 0…1.1 along +x meets the obstacle (Γ = 1).
        assert!(e.ray_interval(&position, &Vec3::x()).is_some());
        assert_eq!(
            o.flags & OBSTACLES_HEADING_INTERSECTS,
            OBSTACLES_HEADING_INTERSECTS
        );

        // Perception carries the same d_i, ḋ_i, nearest point and T_i.
        assert_eq!(p.distance, o.distance);
        assert_eq!(p.distance_rate, o.distance_rate);
        assert_eq!(p.nearest_point, o.nearest_point);
        assert_eq!(p.safe_direction, o.tangent);
        assert_eq!(p.obstacle_seen, 1);
        assert_eq!(p.cloud_points, 800);
    }
}

/// The `T_i` sequence of a Random-mode run with `seed` over the approach.
fn random_run(seed: u64) -> Vec<Vec3> {
    let e = truth();
    let mut r = rng(2); // the same clouds for every seed
    let mut pipe = pipeline(EllipsoidsConfig {
        tangent: TangentChoice::Random,
        seed,
        ..Default::default()
    });
    (0..8u64)
        .map(|k| {
            let position = Vec3::new(0.05 * k as f64, 0.0, 2.0);
            let cloud = sensor_frame(&seen(&e, &position, 600, &mut r), &position);
            let (_, o) = step(&mut pipe, &frame(&cloud, position, 0.5, 0.1 * k as f64), k);
            assert_eq!(o.nearest, 0);
            assert_tangent(&o, &position);
            Vec3::from(o.tangent)
        })
        .collect()
}

#[test]
fn random_tangents_are_reproducible_per_seed_differ_between_seeds_and_are_kept() {
    let a = random_run(3);
    assert_eq!(a, random_run(3), "same seed, same clouds: bit for bit");
    let b = random_run(4);
    assert!(
        a[0].angle(&b[0]) > 1e-3,
        "seeds 3 and 4 drew the same T_i: {} {}",
        a[0],
        b[0]
    );
    // Kept: moving 5 cm straight at the obstacle and re-fitting turns the kept tangent
    // only a little (measured ≤ 0.14° per frame), where a fresh draw would land anywhere
    // on the tangent cone (seeds 3 and 4 differ by ≈ 18°; the cone's opening from
    // ≈ 4.4 m to a ≈ 1.8 m wide obstacle is ≈ 25°).
    for w in a.windows(2) {
        assert!(w[0].angle(&w[1]).to_degrees() < 1.0, "{} → {}", w[0], w[1]);
    }
    // The optimal T_i (same first cloud, same fit) has the smallest angle to the
    // heading of all tangents (eq. equ:ch4:optProblem); the random ones are others.
    let mut r = rng(2);
    let e = truth();
    let position = Vec3::new(0.0, 0.0, 2.0);
    let cloud = sensor_frame(&seen(&e, &position, 600, &mut r), &position);
    let mut opt = pipeline(EllipsoidsConfig::default());
    let (_, o) = step(&mut opt, &frame(&cloud, position, 0.5, 0.0), 0);
    let best = Vec3::from(o.tangent).angle(&Vec3::x());
    for t in [a[0], b[0]] {
        assert!(t.angle(&Vec3::x()) >= best - 1e-9, "{t} beats the optimum");
    }
    assert!(a[0].angle(&Vec3::x()).max(b[0].angle(&Vec3::x())) > best + 1e-3);
}

/// Two obstacles 4.7 m apart across the view: two ids, stable, each fit at its truth;
/// the message lists the nearest first, then the other.
#[test]
fn two_separated_ellipsoids_get_two_stable_ids_nearest_first() {
    let near =
        Ellipsoid::axis_aligned(Vec3::new(4.5, 2.0, 2.0), Vec3::new(0.5, 0.5, 0.5)).expect("valid");
    let far = Ellipsoid::new(
        Vec3::new(6.0, -2.5, 2.0),
        Vec3::new(0.4, 0.7, 0.6),
        Rot3::from_euler_angles(0.0, 0.0, 0.4),
    )
    .expect("valid");
    let mut r = rng(3);
    let mut pipe = pipeline(EllipsoidsConfig::default());
    let mut ids = None;
    for k in 0..10u64 {
        // Drifting left, toward `near`: from y = 0 to 0.9.
        let position = Vec3::new(0.0, 0.1 * k as f64, 2.0);
        let mut points = seen(&near, &position, 500, &mut r);
        points.extend(seen(&far, &position, 500, &mut r));
        let cloud = sensor_frame(&points, &position);
        let (_, o) = step(&mut pipe, &frame(&cloud, position, 1.0, 0.1 * k as f64), k);
        assert_eq!(o.count, 2, "frame {k}: {o:?}");
        let [first, second] = [o.ellipsoids[0], o.ellipsoids[1]];
        assert_ne!(first.id, second.id);
        assert_eq!(first.id, o.nearest, "the nearest comes first");
        // Which is nearest is geometry: `near` is closer from every position here.
        let (d_near, d_far) = (
            near.signed_distance(&position),
            far.signed_distance(&position),
        );
        assert!(d_near < d_far);
        let fit_near = ellipsoid_of(&first);
        let fit_far = ellipsoid_of(&second);
        assert!(
            (fit_near.center - near.center).norm() < 0.03,
            "{fit_near:?}"
        );
        assert!((fit_far.center - far.center).norm() < 0.03, "{fit_far:?}");
        assert!((o.distance - d_near).abs() < 0.03);
        assert_tangent(&o, &position);
        // Ids fixed at the first frame and kept.
        let now = (first.id, second.id);
        assert_eq!(*ids.get_or_insert(now), now, "frame {k}");
        // Entries past `count` are zero.
        assert!(o.ellipsoids[2..]
            .iter()
            .all(|e| *e == FittedEllipsoid::default()));
    }
    // First seen in the order of the clustering, then ids 0 and 1 for good.
    let (a, b) = ids.expect("ran");
    assert_eq!([a.min(b), a.max(b)], [0, 1]);
}

#[test]
fn the_order_is_nearest_first_then_ascending_id() {
    // Three spheres along y; the vehicle moves to the far end so the nearest becomes
    // the one with the highest id.
    let spheres: Vec<Ellipsoid> = [-3.0, 0.0, 3.0]
        .iter()
        .map(|y| Ellipsoid::axis_aligned(Vec3::new(6.0, *y, 2.0), Vec3::repeat(0.5)).expect("ok"))
        .collect();
    let mut r = rng(4);
    let mut pipe = pipeline(EllipsoidsConfig::default());
    let mut last = None;
    for k in 0..4u64 {
        let position = Vec3::new(0.0, -1.0 + k as f64, 2.0);
        let points: Vec<Vec3> = spheres
            .iter()
            .flat_map(|s| seen(s, &position, 300, &mut r))
            .collect();
        let cloud = sensor_frame(&points, &position);
        let (_, o) = step(&mut pipe, &frame(&cloud, position, 1.0, 0.1 * k as f64), k);
        assert_eq!(o.count, 3);
        let listed: Vec<u32> = o.ellipsoids().iter().map(|e| e.id).collect();
        assert_eq!(listed[0], o.nearest);
        assert!(listed[1] < listed[2], "{listed:?}");
        last = Some(o);
    }
    // At y = 2 the sphere at y = 3 is nearest; its id follows the other two's or not —
    // whatever it is, it is listed first.
    let o = last.expect("ran");
    let nearest = ellipsoid_of(&o.ellipsoids[0]);
    assert!((nearest.center - spheres[2].center).norm() < 0.05);
}

#[test]
fn no_obstacle_gives_the_none_values() {
    let mut pipe = pipeline(EllipsoidsConfig::default());
    let position = Vec3::new(0.0, 0.0, 2.0);
    // Points beyond max_range (8 m) and a few stray ones (a cluster too small to fit).
    let cloud: Vec<[f32; 3]> = vec![[20.0, 0.0, 0.0], [3.0, 0.0, 0.0], [3.0, 0.05, 0.0]];
    let (p, o) = step(&mut pipe, &frame(&cloud, position, 1.0, 0.0), 0);
    assert_eq!(p.distance, f64::INFINITY);
    assert_eq!(p.distance_rate, 0.0);
    assert_eq!(p.safe_direction, [0.0; 3]);
    assert_eq!(p.obstacle_seen, 0);
    assert_eq!(p.cloud_points, 2);
    assert_eq!(o.nearest, u32::MAX);
    assert!(!o.has_obstacle());
    assert_eq!(o.count, 0);
    assert_eq!(o.distance, f64::INFINITY);
    assert_eq!(o.tangent, [0.0; 3]);
    assert_eq!(o.flags, 0);
    assert_eq!(o.heading, [1.0, 0.0, 0.0]);
}

#[test]
fn non_finite_inputs_give_no_nan_and_do_not_disturb_the_state() {
    let e = truth();
    let mut r = rng(5);
    let clouds: Vec<(Vec3, Vec<[f32; 3]>)> = (0..6u64)
        .map(|k| {
            let position = Vec3::new(0.1 * k as f64, 0.0, 2.0);
            let mut cloud = sensor_frame(&seen(&e, &position, 500, &mut r), &position);
            // Invalid pixels, as a depth camera reports them.
            cloud.push([f32::NAN, 0.0, 1.0]);
            cloud.push([f32::INFINITY, 1.0, 0.0]);
            cloud.push([1.0, f32::NEG_INFINITY, f32::NAN]);
            (position, cloud)
        })
        .collect();
    let nan3 = Vec3::repeat(f64::NAN);

    let mut clean = pipeline(EllipsoidsConfig::default());
    let mut dirty = pipeline(EllipsoidsConfig::default());
    for (k, (position, cloud)) in clouds.iter().enumerate() {
        let stamp = 0.1 * k as f64;
        let good = frame(cloud, *position, 1.0, stamp);
        let expected = step(&mut clean, &good, k as u64);
        assert_eq!(
            expected.1.cloud_points, 500,
            "invalid pixels are not counted"
        );

        // Bad frames in between: NaN position, stamp, pose; NaN or zero attitude and
        // velocity (heading falls back); infinite position.
        let bad_inputs = [
            FrameInput {
                cloud: CloudInput {
                    vehicle_position: nan3,
                    ..good.cloud
                },
                ..good
            },
            FrameInput {
                cloud: CloudInput {
                    stamp: f64::NAN,
                    ..good.cloud
                },
                ..good
            },
            FrameInput {
                cloud: CloudInput {
                    sensor_pose: Pose::from_parts(nan3.into(), Quat::identity()),
                    ..good.cloud
                },
                ..good
            },
            FrameInput {
                cloud: CloudInput {
                    vehicle_position: Vec3::repeat(f64::INFINITY),
                    ..good.cloud
                },
                ..good
            },
        ];
        for bad in &bad_inputs {
            let (p, o) = step(&mut dirty, bad, k as u64);
            assert_eq!(o.nearest, u32::MAX, "an invalid frame has no nearest");
            assert_eq!(p.distance, f64::INFINITY);
        }
        let got = step(&mut dirty, &good, k as u64);
        assert_eq!(got, expected, "frame {k}: the bad frames left no trace");

        // A NaN attitude and velocity only change the heading source (sensor x here).
        let mut probe = clean.clone();
        let odd = FrameInput {
            cloud: CloudInput {
                vehicle_velocity: nan3,
                ..good.cloud
            },
            attitude: Some(Quat::from_quaternion(Quaternion::new(
                f64::NAN,
                0.0,
                0.0,
                0.0,
            ))),
        };
        let (_, o) = step(&mut probe, &odd, k as u64);
        assert_eq!(o.heading, [1.0, 0.0, 0.0]);
    }
}

#[test]
fn the_heading_is_body_x_then_velocity_then_sensor_x() {
    let yaw90 = Quat::from_axis_angle(&Vec3::z_axis(), std::f64::consts::FRAC_PI_2);
    let sensor = Pose::from_parts(
        Vec3::zeros().into(),
        Quat::from_axis_angle(&Vec3::y_axis(), -std::f64::consts::FRAC_PI_2),
    ); // optical axis up
    let v = Vec3::new(0.0, 0.0, -2.0);
    let close = |a: Vec3, b: Vec3| (a - b).norm() < 1e-12;
    assert!(close(vehicle_heading(Some(&yaw90), &v, &sensor), Vec3::y()));
    assert!(close(vehicle_heading(None, &v, &sensor), -Vec3::z()));
    assert!(close(
        vehicle_heading(None, &Vec3::new(0.001, 0.0, 0.0), &sensor),
        Vec3::z()
    ));
    let nan_q = Quat::from_quaternion(Quaternion::new(0.0, 0.0, 0.0, 0.0));
    assert!(close(
        vehicle_heading(Some(&nan_q), &v, &sensor),
        -Vec3::z()
    ));
    let bad_pose = Pose::from_parts(
        Vec3::zeros().into(),
        Quat::from_quaternion(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0)),
    );
    assert_eq!(
        vehicle_heading(None, &Vec3::repeat(f64::NAN), &bad_pose),
        Vec3::x()
    );
}

#[test]
fn the_nearest_obstacle_pipeline_is_exactly_perceive() {
    let e = truth();
    let mut r = rng(6);
    let params = SensingParams::default();
    let mut state = SensingState::default();
    let mut pipe = NearestObstaclePipeline::new(params);
    assert_eq!(pipe.kind(), NEAREST_OBSTACLE);
    for k in 0..6u64 {
        let position = Vec3::new(0.2 * k as f64, 0.1, 2.0);
        let cloud = sensor_frame(&seen(&e, &position, 400, &mut r), &position);
        let input = frame(&cloud, position, 2.0, 0.1 * k as f64);
        let direct = perceive(&mut state, &params, &input.cloud);
        let out = pipe.process(&input);
        assert_eq!(out.obstacles, None);
        // Bit for bit (never NaN, so `==` on f64 is exact equality).
        assert_eq!(out.perception, direct);
        let h = Header::new(0, k, 0, frame_id::WORLD);
        let a = perception_message(&out.perception, h);
        let b = perception_message(&direct, h);
        assert_eq!(a.distance.to_bits(), b.distance.to_bits());
        assert_eq!(a, b);
    }
}

// ---- the registry on scenario text ----

fn scenario_text(sensing: &str) -> String {
    let path = format!(
        "{}/../../sim/scenarios/default.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let base = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    format!("{base}\n{sensing}\n")
}

fn scenario(sensing: &str) -> (String, Scenario) {
    let text = scenario_text(sensing);
    let s = Scenario::from_toml_str(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"));
    (text, s)
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle present")
        + 1
}

#[test]
fn an_absent_section_is_the_nearest_obstacle_pipeline() {
    let (_, s) = scenario("");
    assert_eq!(pipelines::check(&s), Ok(()));
    assert_eq!(pipelines::ellipsoids_config(&s), Ok(None));
    let built = pipelines::build(&s).expect("builds");
    assert_eq!(built.len(), s.vehicles.len());
    assert!(built.iter().all(|p| p.kind() == NEAREST_OBSTACLE));
    let (_, s) = scenario("[sensing]\nkind = \"nearest_obstacle\"");
    assert_eq!(pipelines::check(&s), Ok(()));
}

#[test]
fn an_ellipsoids_section_is_parsed_with_its_defaults() {
    let (_, s) = scenario("[sensing]\nkind = \"ellipsoids\"\ntangent = \"random\"\nseed = 7");
    assert_eq!(pipelines::check(&s), Ok(()));
    let c = pipelines::ellipsoids_config(&s)
        .expect("valid")
        .expect("ellipsoids");
    assert_eq!(
        c,
        EllipsoidsConfig {
            tangent: TangentChoice::Random,
            seed: 7,
            ..Default::default()
        }
    );
    let built = pipelines::build(&s).expect("builds");
    assert!(built.iter().all(|p| p.kind() == ELLIPSOIDS));
}

#[test]
fn a_bad_config_names_its_field_and_line() {
    // Out of range: the validator's field, under `sensing.`, with its line.
    for (key, value) in [
        ("memory_s", "-1.0"),
        ("match_distance", "0.0"),
        ("match_overlap", "1.5"),
        ("link_distance", "nan"),
        ("min_cluster_points", "4"),
        ("max_range", "2000.0"),
        ("max_inflation", "0.5"),
        ("rate_max_gap_s", "0.0"),
    ] {
        let (text, s) = scenario(&format!(
            "[sensing]\nkind = \"ellipsoids\"\n{key} = {value}"
        ));
        match pipelines::check(&s) {
            Err(ScenarioError::Invalid { field, line, .. }) => {
                assert_eq!(field, format!("sensing.{key}"));
                assert_eq!(line, Some(line_of(&text, &format!("{key} = {value}"))));
            }
            other => panic!("{key}: {other:?}"),
        }
        assert!(pipelines::ellipsoids_config(&s).is_err());
        assert!(pipelines::build(&s).is_err());
    }
    // Unknown keys, wrong types and bad enum values are parse errors naming the key.
    for (line, key) in [
        ("bogus = 1", "bogus"),
        ("tangent = \"sideways\"", "tangent"),
        ("seed = -3", "seed"),
        ("memory_s = \"long\"", "memory_s"),
    ] {
        let (_, s) = scenario(&format!("[sensing]\nkind = \"ellipsoids\"\n{line}"));
        let e = pipelines::check(&s).expect_err(line);
        assert!(
            e.to_string().contains(&format!("sensing.{key}")),
            "{line}: {e}"
        );
    }
    // The chapter-5 pipeline takes no parameters.
    let (_, s) = scenario("[sensing]\nkind = \"nearest_obstacle\"\nmemory_s = 1.0");
    let e = pipelines::check(&s).expect_err("no parameters");
    assert!(e.to_string().contains("sensing.memory_s"), "{e}");
    // An unknown kind names `sensing.kind` and the known ones.
    let (_, s) = scenario("[sensing]\nkind = \"voxels\"");
    match pipelines::check(&s) {
        Err(ScenarioError::Invalid { field, message, .. }) => {
            assert_eq!(field, "sensing.kind");
            assert!(message.contains("nearest_obstacle") && message.contains("ellipsoids"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_registry_lists_both_kinds_with_schemas() {
    let kinds: Vec<&str> = pipelines::PIPELINES.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [NEAREST_OBSTACLE, ELLIPSOIDS]);
    let schema = (pipelines::PIPELINES[1].schema)().to_value();
    let props = schema["properties"].as_object().expect("properties");
    for key in [
        "tangent",
        "seed",
        "memory_s",
        "match_distance",
        "link_distance",
    ] {
        assert!(props.contains_key(key), "{key}: {schema}");
    }
    assert_eq!(schema["additionalProperties"], false);
    let empty = (pipelines::PIPELINES[0].schema)().to_value();
    assert_eq!(empty["additionalProperties"], false);
}

#[test]
fn a_camera_the_chapter5_pipeline_cannot_use_is_named() {
    // range_max 0.08 m: valid for the scenario layer (> range_min), but below the
    // chapter-5 pipeline's 0.1 m minimum range.
    let text = scenario_text("").replacen(
        "rate_hz = 30.0",
        "rate_hz = 30.0\nrange_min = 0.01\nrange_max = 0.08",
        1,
    );
    let s = Scenario::from_toml_str(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"));
    match pipelines::check(&s) {
        Err(ScenarioError::Invalid { field, line, .. }) => {
            assert_eq!(field, "vehicles[0].camera.range_max");
            assert_eq!(line, Some(line_of(&text, "range_max = 0.08")));
        }
        other => panic!("{other:?}"),
    }
    assert!(pipelines::build(&s).is_err());
    // The ellipsoids pipeline does not clip to the camera: the same vehicle is fine.
    let s = Scenario::from_toml_str(
        &format!("{text}\n[sensing]\nkind = \"ellipsoids\"\n"),
        "t.toml",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(pipelines::check(&s), Ok(()));
}

/// World points of `e` seen by an 87° × 58° pinhole camera with `w × h` rays at
/// `camera` looking along the unit `forward` (up as near world z as possible), range
/// 8 m, noise-free: the patch of the surface in the field of view.
fn camera_patch(e: &Ellipsoid, camera: &Vec3, forward: &Vec3, w: usize, h: usize) -> Vec<Vec3> {
    let left = Vec3::z()
        .cross(forward)
        .try_normalize(1e-6)
        .unwrap_or_else(Vec3::y);
    let up = forward.cross(&left);
    let (th, tv) = (43.5f64.to_radians().tan(), 29f64.to_radians().tan());
    let mut out = Vec::new();
    for j in 0..h {
        for i in 0..w {
            let u = th * (2.0 * (i as f64 + 0.5) / w as f64 - 1.0);
            let v = tv * (2.0 * (j as f64 + 0.5) / h as f64 - 1.0);
            let dir = (forward + left * u + up * v).normalize();
            if let Some((t0, _)) = e.ray_interval(camera, &dir) {
                if t0 > 0.0 && t0 <= 8.0 {
                    out.push(camera + dir * t0);
                }
            }
        }
    }
    out
}

/// The thesis's single chapter-4 obstacle (centre [5, 3, −3], semi-axes 5, 7, 2) flown
/// round at ≈ 1 m (d₀) in its symmetry plane x = 5, the camera along the direction of
/// motion: every frame sees a different small patch (or nothing, where the surface
/// curves away), no frame the whole obstacle. The obstacle must keep one id, and `d_i`
/// must converge to the true clearance and stay there, also while nothing is in view
/// (before accumulation, each patch's fit replaced the track: slivers 3 cm thick far
/// from the vehicle, `d_i` off by metres, a new id whenever the obstacle came back, the
/// track lost over the blind stretches).
#[test]
fn partial_views_of_a_large_ellipsoid_keep_one_id_and_converge_d() {
    use aviary_sensing::{EllipsoidPerception, EllipsoidPerceptionParams};
    let e = Ellipsoid::axis_aligned(Vec3::new(5.0, 3.0, -3.0), Vec3::new(5.0, 7.0, 2.0))
        .expect("valid");
    let mut perception = EllipsoidPerception::new(EllipsoidPerceptionParams::default()).unwrap();
    // The offset curve of the cross-section ellipse (y − 3)²/49 + (z + 3)²/4 = 1 at 1 m,
    // from the far +y end over the top, round the −y end and underneath (θ = 10°…330°).
    let at = |theta: f64| {
        let s = Vec3::new(5.0, 3.0 + 7.0 * theta.cos(), -3.0 + 2.0 * theta.sin());
        let n = Vec3::new(0.0, theta.cos() / 7.0, theta.sin() / 2.0).normalize();
        s + n
    };
    let (mut theta, mut stamp) = (10f64.to_radians(), 0.0);
    let mut id = None;
    let mut worst_late = 0.0f64;
    let mut k = 0usize;
    let mut observed = 0usize;
    let mut empty_frames = 0;
    while theta < 330f64.to_radians() {
        let p = at(theta);
        let forward = (at(theta + 1e-4) - p).normalize();
        let points = camera_patch(&e, &p, &forward, 80, 60);
        if points.is_empty() {
            empty_frames += 1;
        }
        let out = perception.perceive(&points, p, forward, stamp);
        let truth = e.signed_distance(&p);
        if let Some(n) = out.nearest {
            assert_eq!(*id.get_or_insert(n.id), n.id, "frame {k}: id changed");
            assert_eq!(out.obstacles.len(), 1, "frame {k}: {:?}", out.obstacles);
            observed += 1;
            // The first sighting is a far strip ahead (looking along the surface): its
            // fit cannot know the unseen surface below the vehicle.
            if observed > 5 {
                worst_late = worst_late.max((n.distance - truth).abs());
            }
        } else {
            assert!(id.is_none(), "frame {k}: the obstacle was forgotten");
        }
        // ≈ 3 cm of arc per 1/30 s frame at 1 m/s.
        let step = 0.033 / (at(theta + 1e-4) - p).norm() * 1e-4;
        theta += step;
        stamp += 1.0 / 30.0;
        k += 1;
    }
    assert!(k > 500, "{k} frames");
    assert!(
        empty_frames > 0,
        "some frames see nothing: the memory must carry d"
    );
    assert!(
        worst_late < 0.1,
        "5 frames after the first sighting d_i stays within 0.1 m of the truth: worst \
         {worst_late:.3}"
    );
}
