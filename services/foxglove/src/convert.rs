//! Message-level conversions: timestamps, transforms, poses, clouds, logs. Every
//! function copies fields as they are (NaN stays NaN); quaternions are stored
//! `(w, x, y, z)` in Aviary and `{x, y, z, w}` in Foxglove.

use aviary_interfaces::msgs::{event_kind, Event};
use foxglove::messages::{
    log::Level, packed_element_field::NumericType, FrameTransform, FrameTransforms, Log,
    PackedElementField, PointCloud, Pose, PoseInFrame, Quaternion, Timestamp, Vector3,
};
use foxglove::Encode;

use crate::channels::FRAME_WORLD;

/// Sim time [ns] as a Foxglove timestamp (saturating past u32::MAX s).
pub fn timestamp(ns: u64) -> Timestamp {
    let sec = (ns / 1_000_000_000).min(u64::from(u32::MAX)) as u32;
    let nsec = (ns % 1_000_000_000) as u32;
    Timestamp::new_checked(sec, nsec).unwrap_or(Timestamp::MAX)
}

/// An Aviary `(w, x, y, z)` quaternion as Foxglove's `{x, y, z, w}`.
pub fn quaternion(wxyz: [f64; 4]) -> Quaternion {
    let [w, x, y, z] = wxyz;
    Quaternion { x, y, z, w }
}

pub fn vector3(p: [f64; 3]) -> Vector3 {
    Vector3 {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// The pose whose translation is `position` and rotation `attitude` (child → parent).
pub fn pose(position: [f64; 3], attitude: [f64; 4]) -> Pose {
    Pose {
        position: Some(vector3(position)),
        orientation: Some(quaternion(attitude)),
    }
}

/// A one-transform message `world` → `child`, filled by [`set_transform`].
pub fn frame_transforms(child: &str) -> FrameTransforms {
    FrameTransforms {
        transforms: vec![FrameTransform {
            timestamp: None,
            parent_frame_id: FRAME_WORLD.to_string(),
            child_frame_id: child.to_string(),
            translation: None,
            rotation: None,
        }],
    }
}

/// Sets the transform of a [`frame_transforms`] message: the child frame's origin is
/// at `position` in the world and `attitude` rotates child → world.
pub fn set_transform(
    m: &mut FrameTransforms,
    ts: Timestamp,
    position: [f64; 3],
    attitude: [f64; 4],
) {
    for t in &mut m.transforms {
        t.timestamp = Some(ts);
        t.translation = Some(vector3(position));
        t.rotation = Some(quaternion(attitude));
    }
}

/// A pose message in the world frame, filled by [`set_pose`].
pub fn pose_in_world() -> PoseInFrame {
    PoseInFrame {
        timestamp: None,
        frame_id: FRAME_WORLD.to_string(),
        pose: None,
    }
}

pub fn set_pose(m: &mut PoseInFrame, ts: Timestamp, position: [f64; 3], attitude: [f64; 4]) {
    m.timestamp = Some(ts);
    m.pose = Some(pose(position, attitude));
}

/// Bytes between points: three f32 (`aviary::Point`).
pub const POINT_STRIDE: u32 = 12;

/// A point-cloud message in `frame` (identity pose: the points are in that frame) with
/// the `x, y, z` float32 fields of `aviary::Point`; its data is added by
/// [`encode_cloud`].
pub fn point_cloud(frame: &str) -> PointCloud {
    let field = |name: &str, offset| PackedElementField {
        name: name.to_string(),
        offset,
        r#type: NumericType::Float32 as i32,
    };
    PointCloud {
        timestamp: None,
        frame_id: frame.to_string(),
        pose: Some(pose([0.0; 3], [1.0, 0.0, 0.0, 0.0])),
        point_stride: POINT_STRIDE,
        fields: vec![field("x", 0), field("y", 4), field("z", 8)],
        data: Default::default(),
    }
}

/// Protobuf key of `PointCloud.data`: field 6, wire type 2 (length-delimited).
const CLOUD_DATA_KEY: u8 = (6 << 3) | 2;

/// Encodes `cloud` (with empty `data`) followed by its `data` field holding `points`:
/// protobuf fields may come in any order, so the points are copied once, straight
/// into `buf`, rather than first into a `Bytes` the message owns.
pub fn encode_cloud(cloud: &PointCloud, points: &[u8], buf: &mut Vec<u8>) {
    buf.clear();
    buf.reserve(64 + points.len() + 10);
    // Growable Vec: encoding cannot fail; an empty `data` field is not written.
    let _ = cloud.encode(buf);
    if !points.is_empty() {
        buf.push(CLOUD_DATA_KEY);
        let mut n = points.len() as u64;
        while n >= 0x80 {
            buf.push((n as u8) | 0x80);
            n >>= 7;
        }
        buf.push(n as u8);
        buf.extend_from_slice(points);
    }
}

/// Log level of an event kind: faults are errors, collisions warnings, the rest info.
pub fn log_level(kind: u32) -> Level {
    match kind {
        event_kind::FAULT => Level::Error,
        event_kind::COLLISION => Level::Warning,
        _ => Level::Info,
    }
}

/// Fills `log` from `e`: its text (NUL padding stripped, invalid UTF-8 replaced),
/// `name` = its source, the level from its kind.
pub fn set_log(log: &mut Log, e: &Event) {
    log.timestamp = Some(timestamp(e.header.stamp_ns));
    log.level = log_level(e.kind) as i32;
    log.message.clear();
    log.message.push_str(&nul_terminated(&e.text));
    log.name.clear();
    log.name.push_str(&nul_terminated(&e.source));
}

/// The text before the first NUL of a fixed-size UTF-8 field.
fn nul_terminated(bytes: &[u8]) -> std::borrow::Cow<'_, str> {
    let end = bytes.iter().position(|b| *b == 0).unwrap_or(bytes.len());
    String::from_utf8_lossy(&bytes[..end])
}
