//! Each conversion's defining property, decoded back with the SDK's own decoders.

use std::path::Path;

use aviary_interfaces::math::{Mat3, Quat, Vec3};
use aviary_interfaces::msgs::{
    event_kind, AgentState, AvoidanceState, Beacon, Clock, CloudHeader, Event, Header, Point,
    State, SwarmHeader, TrajectoryReference, BEACON_AT_GOAL, BEACON_NEAR_OBSTACLE,
    MODE_OBSTACLE_AVOIDANCE, MODE_PURE_PURSUIT, RUN_LEVEL, STATUS_COLLIDING,
};
use aviary_interfaces::scenario::{ObstacleConfig, Scenario};
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::zero_copy::{as_bytes, slice_as_bytes, PlainOldDataWithoutPadding};
use foxglove::messages::{
    line_primitive, log::Level, Color, FrameTransforms, Log, PointCloud, PoseInFrame, Quaternion,
    SceneUpdate,
};
use foxglove::Decode;

use super::*;

fn scenario(file: &str) -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../sim/scenarios")
        .join(file);
    Scenario::from_file(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Everything one call produced: (channel topic, log time, bytes).
fn run(
    fox: &mut FoxgloveConverter,
    f: impl FnOnce(
        &mut FoxgloveConverter,
        &mut dyn FnMut(usize, u64, &[u8]) -> Result<(), ()>,
    ) -> Result<(), ()>,
) -> Vec<(String, u64, Vec<u8>)> {
    let topics: Vec<String> = fox.channels().iter().map(|c| c.topic.clone()).collect();
    let mut got = Vec::new();
    let mut out = |ch: usize, t: u64, d: &[u8]| -> Result<(), ()> {
        got.push((topics[ch].clone(), t, d.to_vec()));
        Ok(())
    };
    f(fox, &mut out).expect("the sink never fails here");
    got
}

fn feed(
    fox: &mut FoxgloveConverter,
    kind: TopicKind,
    v: Option<u32>,
    t: u64,
    payload: &[u8],
) -> Vec<(String, u64, Vec<u8>)> {
    run(fox, |fox, out| {
        fox.message(kind, v, t, payload, &mut |c, t, d| out(c, t, d))
    })
}

fn rotate(q: &Quaternion, v: Vec3) -> Vec3 {
    let q = Quat::from_quaternion(aviary_interfaces::math::nalgebra::Quaternion::new(
        q.w, q.x, q.y, q.z,
    ));
    q * v
}

fn state(v: u32, t: u64, position: [f64; 3], attitude: Quat) -> State {
    State {
        header: Header::new(v, t / 10_000_000, t, 0),
        position,
        attitude: aviary_interfaces::msgs::quat_to_array(&attitude),
        ..Default::default()
    }
}

#[test]
fn every_channel_is_a_wellknown_protobuf_schema() {
    let fox = FoxgloveConverter::new(&scenario("two_vehicles.toml"));
    let topics: Vec<&str> = fox.channels().iter().map(|c| c.topic.as_str()).collect();
    for want in [
        "/foxglove/scene",
        "/foxglove/log",
        "/foxglove/v0/tf",
        "/foxglove/v1/camera_tf",
        "/foxglove/v0/log",
        "/foxglove/v0/pose",
        "/foxglove/v1/cloud",
        "/foxglove/v1/path",
    ] {
        assert!(topics.contains(&want), "{want} missing from {topics:?}");
    }
    for c in fox.channels() {
        assert!(c.schema_name.starts_with("foxglove."), "{c:?}");
        assert_eq!(
            (c.schema_encoding.as_str(), c.message_encoding.as_str()),
            ("protobuf", "protobuf")
        );
        assert!(
            !c.schema_data.is_empty(),
            "{}: no FileDescriptorSet",
            c.topic
        );
    }
    let schema = |t: &str| {
        fox.channels()
            .iter()
            .find(|c| c.topic == t)
            .map(|c| c.schema_name.clone())
    };
    assert_eq!(
        schema("/foxglove/v0/tf").as_deref(),
        Some("foxglove.FrameTransforms")
    );
    assert_eq!(
        schema("/foxglove/v1/camera_tf").as_deref(),
        Some("foxglove.FrameTransforms")
    );
    assert_eq!(
        schema("/foxglove/v0/pose").as_deref(),
        Some("foxglove.PoseInFrame")
    );
    assert_eq!(
        schema("/foxglove/v0/cloud").as_deref(),
        Some("foxglove.PointCloud")
    );
    assert_eq!(schema("/foxglove/log").as_deref(), Some("foxglove.Log"));
}

#[test]
fn a_vehicle_without_reference_or_avoidance_has_no_scene_channel() {
    let mut s = scenario("default.toml");
    s.vehicles[0].model = aviary_interfaces::scenario::KindTable::of("integrator");
    s.strategy = aviary_interfaces::scenario::KindTable::of("reactive_ch5");
    let fox = FoxgloveConverter::new(&s);
    assert!(fox
        .channels()
        .iter()
        .all(|c| c.topic != "/foxglove/v0/path" && c.topic != "/foxglove/v0/avoidance"));
    let ch4 = FoxgloveConverter::new(&scenario("ch4_single_ellipsoid.toml"));
    assert!(ch4
        .channels()
        .iter()
        .any(|c| c.topic == "/foxglove/v0/avoidance"));
}

#[test]
fn the_body_transform_maps_the_body_origin_to_the_state_position() {
    let mut fox = FoxgloveConverter::new(&scenario("two_vehicles.toml"));
    let att = Quat::from_euler_angles(0.3, -0.2, 1.1);
    let s = state(1, 2_500_000_000, [1.0, -2.0, 3.5], att);
    let got = feed(
        &mut fox,
        TopicKind::State,
        Some(1),
        2_500_000_000,
        as_bytes(&s),
    );
    assert_eq!(got.len(), 2, "one transform and one pose");
    let (topic, t, data) = &got[0];
    assert_eq!((topic.as_str(), *t), ("/foxglove/v1/tf", 2_500_000_000));
    let tf = FrameTransforms::decode(data.as_slice()).expect("decodes");
    let tr = &tf.transforms[0];
    assert_eq!(
        (tr.parent_frame_id.as_str(), tr.child_frame_id.as_str()),
        ("world", "v1/body")
    );
    let ts = tr.timestamp.expect("stamped");
    assert_eq!((ts.sec(), ts.nsec()), (2, 500_000_000));
    let r = tr.rotation.expect("rotation");
    let p = tr.translation.expect("translation");
    // Body point b ↦ R b + p: the origin lands on the position, and the rotation is the
    // State's (w, x, y, z) quaternion, not a permutation of it.
    assert_eq!([p.x, p.y, p.z], s.position);
    assert_eq!([r.w, r.x, r.y, r.z], s.attitude);
    let b = Vec3::new(0.7, -0.1, 0.4);
    let world = rotate(&r, b) + Vec3::new(p.x, p.y, p.z);
    let want = s.attitude() * b + s.position();
    assert!((world - want).norm() < 1e-12, "{world} vs {want}");

    let (topic, _, data) = &got[1];
    assert_eq!(topic, "/foxglove/v1/pose");
    let pose = PoseInFrame::decode(data.as_slice()).expect("decodes");
    assert_eq!(pose.frame_id, "world");
    let pp = pose.pose.expect("pose");
    assert_eq!(pp.position, Some(p));
    assert_eq!(pp.orientation, Some(r));
}

#[test]
fn nan_is_passed_through_and_bad_payloads_are_skipped() {
    let mut fox = FoxgloveConverter::new(&scenario("default.toml"));
    let s = state(0, 0, [f64::NAN, 0.0, 1.0], Quat::identity());
    let got = feed(&mut fox, TopicKind::State, Some(0), 0, as_bytes(&s));
    let tf = FrameTransforms::decode(got[0].2.as_slice()).expect("decodes");
    assert!(tf.transforms[0].translation.expect("t").x.is_nan());

    let bytes = as_bytes(&s);
    for len in [0, 1, bytes.len() - 1, bytes.len() + 1] {
        let mut b = bytes.to_vec();
        b.resize(len, 0);
        for kind in [
            TopicKind::State,
            TopicKind::Clock,
            TopicKind::Events,
            TopicKind::Reference,
            TopicKind::Avoidance,
        ] {
            assert!(
                feed(&mut fox, kind, Some(0), 0, &b).is_empty(),
                "{kind:?} of {len} bytes"
            );
        }
    }
    // An unknown vehicle is skipped too.
    assert!(feed(&mut fox, TopicKind::State, Some(7), 0, bytes).is_empty());
    let r = fox.last_rejection().expect("rejected");
    assert_eq!(r.to_string(), "/v7/state: no vehicle 7 in this run");
    assert!(feed(&mut fox, TopicKind::State, None, 0, bytes).is_empty());
    assert_eq!(fox.rejected(), 4 * 5 + 2);
    // Kinds with no Foxglove view produce nothing and are not rejections.
    assert!(feed(&mut fox, TopicKind::Command, Some(0), 0, &[1, 2, 3]).is_empty());
    assert_eq!(fox.rejected(), 22);
}

#[test]
fn a_cloud_is_its_points_in_the_camera_frame_with_the_camera_transform() {
    let mut fox = FoxgloveConverter::new(&scenario("default.toml"));
    let att = Quat::from_euler_angles(0.0, 0.2, -0.5);
    let h = CloudHeader {
        header: Header::new(0, 3, 30_000_000, 2),
        sensor_position: [4.0, 5.0, 6.0],
        sensor_attitude: aviary_interfaces::msgs::quat_to_array(&att),
        width: 160,
        height: 120,
        range_max: 10.0,
    };
    // Enough points that the data length needs a multi-byte varint.
    let pts: Vec<Point> = (0..1000)
        .map(|i| Point {
            x: i as f32,
            y: -(i as f32) * 0.5,
            z: f32::NAN,
        })
        .collect();
    let got = run(&mut fox, |fox, out| {
        fox.cloud(0, 30_000_000, &h, &pts, &mut |c, t, d| out(c, t, d))
    });
    assert_eq!(got.len(), 2);
    assert_eq!(got[0].0, "/foxglove/v0/camera_tf");
    let tf = FrameTransforms::decode(got[0].2.as_slice()).expect("decodes");
    let tr = &tf.transforms[0];
    assert_eq!(tr.child_frame_id, "v0/camera");
    let r = tr.rotation.expect("r");
    assert_eq!([r.w, r.x, r.y, r.z], h.sensor_attitude);
    let p = tr.translation.expect("t");
    assert_eq!([p.x, p.y, p.z], h.sensor_position);

    assert_eq!(got[1].0, "/foxglove/v0/cloud");
    let c = PointCloud::decode(got[1].2.as_slice()).expect("decodes");
    assert_eq!(c.frame_id, "v0/camera");
    assert_eq!(c.point_stride, 12);
    let fields: Vec<(&str, u32)> = c
        .fields
        .iter()
        .map(|f| (f.name.as_str(), f.offset))
        .collect();
    assert_eq!(fields, [("x", 0), ("y", 4), ("z", 8)]);
    assert_eq!(
        c.data.as_ref(),
        aviary_interfaces::zero_copy::slice_as_bytes(&pts)
    );
    assert_eq!(c.data.len() / 12, pts.len());
    assert_eq!(c.timestamp.map(|t| t.total_nanos()), Some(30_000_000));

    // An empty cloud is an empty cloud (no data field), not a failure.
    let got = run(&mut fox, |fox, out| {
        fox.cloud(0, 40_000_000, &h, &[], &mut |c, t, d| out(c, t, d))
    });
    let c = PointCloud::decode(got[1].2.as_slice()).expect("decodes");
    assert!(c.data.is_empty());
}

/// R = Rz(yaw)·Ry(pitch)·Rx(roll), written out by hand.
fn rzyx(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    let rx = Mat3::new(1.0, 0.0, 0.0, 0.0, cr, -sr, 0.0, sr, cr);
    let ry = Mat3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
    let rz = Mat3::new(cy, -sy, 0.0, sy, cy, 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

#[test]
fn the_ellipsoid_is_a_sphere_primitive_of_size_2a_2b_2c_in_its_orientation() {
    let o = ObstacleConfig::Ellipsoid {
        center: [1.0, 2.0, 3.0],
        semi_axes: [5.0, 7.0, 2.0],
        rotation_deg: [10.0, -25.0, 60.0],
    };
    let e = obstacle_entity(3, &o);
    assert_eq!(e.id, "obstacle/3");
    assert_eq!(e.frame_id, "world");
    let s = &e.spheres[0];
    let size = s.size.expect("size");
    assert_eq!([size.x, size.y, size.z], [10.0, 14.0, 4.0]);
    let pose = s.pose.expect("pose");
    let c = pose.position.expect("p");
    assert_eq!([c.x, c.y, c.z], [1.0, 2.0, 3.0]);
    let q = pose.orientation.expect("q");
    let r = rzyx(
        10f64.to_radians(),
        (-25f64).to_radians(),
        60f64.to_radians(),
    );
    for axis in [Vec3::x(), Vec3::y(), Vec3::z()] {
        let got = rotate(&q, axis);
        assert!(
            (got - r * axis).norm() < 1e-12,
            "{axis}: {got} vs {}",
            r * axis
        );
    }
}

#[test]
fn the_other_obstacles_keep_their_true_size() {
    let box_ = obstacle_entity(
        0,
        &ObstacleConfig::Box {
            center: [0.0; 3],
            half_extents: [1.0, 2.0, 3.0],
            yaw_deg: 90.0,
        },
    );
    let c = &box_.cubes[0];
    let s = c.size.expect("size");
    assert_eq!([s.x, s.y, s.z], [2.0, 4.0, 6.0]);
    // Yaw 90°: the box's x axis points along world y.
    let x = rotate(&c.pose.expect("p").orientation.expect("q"), Vec3::x());
    assert!((x - Vec3::y()).norm() < 1e-12, "{x}");

    let sphere = obstacle_entity(
        1,
        &ObstacleConfig::Sphere {
            center: [0.0; 3],
            radius: 1.5,
        },
    );
    let s = sphere.spheres[0].size.expect("size");
    assert_eq!([s.x, s.y, s.z], [3.0; 3]);

    let cyl = obstacle_entity(
        2,
        &ObstacleConfig::Cylinder {
            center: [0.0; 3],
            radius: 0.5,
            half_height: 2.0,
        },
    );
    let s = cyl.cylinders[0].size.expect("size");
    assert_eq!([s.x, s.y, s.z], [1.0, 1.0, 4.0]);

    let mesh = obstacle_entity(
        3,
        &ObstacleConfig::Mesh {
            vertices: vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        },
    );
    let t = &mesh.triangles[0];
    assert_eq!(t.points.len(), 4);
    assert_eq!(t.indices, [0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3]);
}

#[test]
fn the_world_scene_is_republished_every_second_of_sim_time() {
    let s = scenario("ch4_single_ellipsoid.toml");
    let mut fox = FoxgloveConverter::new(&s);
    let mut scenes = Vec::new();
    for frame in 0..=350u64 {
        let t = frame * 10_000_000;
        let c = Clock {
            header: Header::new(u32::MAX, frame, t, 0),
            dt_ns: 10_000_000,
            final_frame: 350,
            flags: 0,
            pad: 0,
        };
        for (topic, lt, data) in feed(&mut fox, TopicKind::Clock, None, t, as_bytes(&c)) {
            assert_eq!(topic, "/foxglove/scene");
            scenes.push((lt, SceneUpdate::decode(data.as_slice()).expect("decodes")));
        }
    }
    let times: Vec<u64> = scenes.iter().map(|(t, _)| *t).collect();
    assert_eq!(times, [0, 1_000_000_000, 2_000_000_000, 3_000_000_000]);
    let ids: Vec<&str> = scenes[3].1.entities.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["obstacle/0", "goal/v0"]);
    let size = scenes[3].1.entities[0].spheres[0].size.expect("size");
    assert_eq!([size.x, size.y, size.z], [10.0, 14.0, 4.0]);
    let goal = scenes[3].1.entities[1].spheres[0]
        .pose
        .expect("p")
        .position
        .expect("p");
    assert_eq!([goal.x, goal.y, goal.z], s.vehicles[0].goal);
    assert_eq!(
        scenes[3].1.entities[0].timestamp.map(|t| t.total_nanos()),
        Some(3_000_000_000)
    );
}

#[test]
fn the_reference_path_is_decimated_and_its_publication_bounded() {
    let mut fox = FoxgloveConverter::new(&scenario("default.toml"));
    let mut published = Vec::new();
    // 20 s at 100 Hz, 1 m/s along x: 2,000 references, 0.01 m apart.
    for k in 0..2000u64 {
        let t = k * 10_000_000;
        let r = TrajectoryReference {
            header: Header::new(0, k, t, 0),
            position: [k as f64 * 0.01, 0.0, 1.0],
            mode: MODE_PURE_PURSUIT,
            ..Default::default()
        };
        for (topic, lt, data) in feed(&mut fox, TopicKind::Reference, Some(0), t, as_bytes(&r)) {
            assert_eq!(topic, "/foxglove/v0/path");
            published.push((lt, SceneUpdate::decode(data.as_slice()).expect("decodes")));
        }
    }
    // At most one publication per 250 ms of sim time.
    assert!(
        published.len() <= 20 * 4 + 1,
        "{} publications",
        published.len()
    );
    assert!(published
        .windows(2)
        .all(|w| w[1].0 - w[0].0 >= PATH_MIN_INTERVAL_NS));
    let (_, last) = published.last().expect("published");
    let line = &last.entities[0].lines[0];
    assert_eq!(last.entities[0].id, "v0/reference_path");
    // Decimated to ≥ 0.1 m spacing: ~200 points for the 20 m, not 2,000.
    assert!(
        line.points.len() <= 201 && line.points.len() >= 150,
        "{}",
        line.points.len()
    );
    assert_eq!(line.points[0].x, 0.0);
    assert!(line
        .points
        .windows(2)
        .all(|w| w[1].x - w[0].x >= PATH_MIN_SPACING_M - 1e-9));

    // However long the flight, the path stays bounded and keeps both ends.
    let mut p = PathDecimator::default();
    for k in 0..1_000_000 {
        p.push([k as f64 * 0.05, 0.0, 0.0]);
    }
    assert!(p.points().len() <= PATH_MAX_POINTS);
    assert_eq!(p.points()[0].x, 0.0);
    assert!(p.points().last().expect("last").x > 49_000.0);
}

#[test]
fn the_avoidance_plane_follows_the_mode_and_is_deleted_after() {
    let mut fox = FoxgloveConverter::new(&scenario("ch4_single_ellipsoid.toml"));
    let n = Vec3::new(1.0, 1.0, 0.5).normalize();
    let a = |mode, t| AvoidanceState {
        header: Header::new(0, t / 10_000_000, t, 0),
        plane_normal: n.into(),
        mode,
        ..Default::default()
    };
    // Pure pursuit with no plane shown: nothing to delete.
    feed(
        &mut fox,
        TopicKind::State,
        Some(0),
        0,
        as_bytes(&state(0, 0, [2.0, 3.0, 4.0], Quat::identity())),
    );
    assert!(
        feed(
            &mut fox,
            TopicKind::Avoidance,
            Some(0),
            0,
            as_bytes(&a(MODE_PURE_PURSUIT, 0))
        )
        .is_empty(),
        "nothing to delete"
    );
    // Avoiding at 10 ms, drained before the State of 10 ms: it waits for it.
    assert!(feed(
        &mut fox,
        TopicKind::Avoidance,
        Some(0),
        10_000_000,
        as_bytes(&a(MODE_OBSTACLE_AVOIDANCE, 10_000_000))
    )
    .is_empty());
    let got = feed(
        &mut fox,
        TopicKind::State,
        Some(0),
        10_000_000,
        as_bytes(&state(0, 10_000_000, [2.0, 3.0, 4.5], Quat::identity())),
    );
    let topics: Vec<&str> = got.iter().map(|g| g.0.as_str()).collect();
    assert_eq!(
        topics,
        [
            "/foxglove/v0/tf",
            "/foxglove/v0/pose",
            "/foxglove/v0/avoidance"
        ]
    );
    let plane = got[2].clone();
    assert_eq!(plane.1, 10_000_000, "logged at the avoidance state's time");
    // A later State does not move that plane.
    feed(
        &mut fox,
        TopicKind::State,
        Some(0),
        50_000_000,
        as_bytes(&state(0, 50_000_000, [9.0, 9.0, 9.0], Quat::identity())),
    );
    let u = SceneUpdate::decode(plane.2.as_slice()).expect("decodes");
    let e = &u.entities[0];
    assert_eq!(e.id, "v0/avoidance_plane");
    let cube = &e.cubes[0];
    let pose = cube.pose.expect("pose");
    let c = pose.position.expect("p");
    assert_eq!([c.x, c.y, c.z], [2.0, 3.0, 4.5]);
    let normal = rotate(&pose.orientation.expect("q"), Vec3::z());
    assert!((normal - n).norm() < 1e-12, "{normal} vs {n}");
    let size = cube.size.expect("size");
    assert!(
        size.z < 0.1 * size.x && size.x == size.y,
        "a thin square: {size:?}"
    );

    let got = feed(
        &mut fox,
        TopicKind::Avoidance,
        Some(0),
        20_000_000,
        as_bytes(&a(MODE_PURE_PURSUIT, 20_000_000)),
    );
    let u = SceneUpdate::decode(got[0].2.as_slice()).expect("decodes");
    assert!(u.entities.is_empty());
    assert_eq!(u.deletions[0].id, "v0/avoidance_plane");
    assert!(
        feed(
            &mut fox,
            TopicKind::Avoidance,
            Some(0),
            30_000_000,
            as_bytes(&a(MODE_PURE_PURSUIT, 30_000_000))
        )
        .is_empty(),
        "deleted once"
    );

    // A normal along −z is a half turn, not the identity.
    let q = avoidance_plane([0.0; 3], [0.0, 0.0, -1.0])
        .pose
        .expect("p")
        .orientation
        .expect("q");
    assert!((rotate(&q, Vec3::z()) + Vec3::z()).norm() < 1e-12);
}

#[test]
fn the_log_carries_the_event_text_its_source_and_level() {
    let mut fox = FoxgloveConverter::new(&scenario("default.toml"));
    for (kind, level, v) in [
        (event_kind::FAULT, Level::Error, None),
        (event_kind::COLLISION, Level::Warning, Some(0)),
        (event_kind::GOAL_REACHED, Level::Info, Some(0)),
        (event_kind::MODE_SWITCH, Level::Info, Some(0)),
    ] {
        let text = "planning: late output at frame 120 — ±2 µs";
        let e = Event::new(
            Header::new(0, 120, 1_200_000_000, 0),
            kind,
            1,
            0.5,
            "planning",
            text,
        );
        let got = feed(&mut fox, TopicKind::Events, v, 1_200_000_000, as_bytes(&e));
        assert_eq!(got.len(), 1);
        let want = match v {
            None => "/foxglove/log",
            Some(_) => "/foxglove/v0/log",
        };
        assert_eq!(got[0].0, want, "run events and vehicle events apart");
        let log = Log::decode(got[0].2.as_slice()).expect("decodes");
        assert_eq!(log.message, text);
        assert_eq!(log.message, e.text_str());
        assert_eq!(log.name, "planning");
        assert_eq!(log.level, level as i32, "{kind}");
        assert_eq!(log.timestamp.map(|t| t.total_nanos()), Some(1_200_000_000));
    }
    // A text filling the whole field (no NUL) is kept whole.
    let long = "x".repeat(aviary_interfaces::msgs::EVENT_TEXT_LEN);
    let e = Event::new(
        Header::new(0, 0, 0, 0),
        event_kind::INFO,
        0,
        0.0,
        "sim",
        &long,
    );
    let got = feed(&mut fox, TopicKind::Events, None, 0, as_bytes(&e));
    assert_eq!(
        Log::decode(got[0].2.as_slice()).expect("decodes").message,
        long
    );
}

#[test]
fn timestamps_split_nanoseconds_and_saturate() {
    let t = convert::timestamp(12_345_678_901);
    assert_eq!((t.sec(), t.nsec()), (12, 345_678_901));
    assert_eq!(convert::timestamp(u64::MAX).sec(), u32::MAX);
}

#[test]
fn no_foxglove_channel_is_mistaken_for_an_aviary_topic() {
    // Replay, resim, the summary and `topic` skip channels the topic table does not
    // name: every Foxglove topic must be one of those.
    let fox = FoxgloveConverter::new(&scenario("two_vehicles.toml"));
    for c in fox.channels() {
        assert_eq!(
            aviary_interfaces::topics::parse_relative(&c.topic),
            None,
            "{} parses as an Aviary topic",
            c.topic
        );
    }
}

// ---- swarm runs -----------------------------------------------------------------

mod swarm;
