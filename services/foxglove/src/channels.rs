//! The output channels and the frame names.

use foxglove::Encode;

/// Root frame of every Foxglove message: the world frame, ENU, z up.
pub const FRAME_WORLD: &str = "world";

/// One Foxglove output channel: a topic with its well-known schema.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FoxgloveChannel {
    /// MCAP topic, e.g. `/foxglove/v0/pose`.
    pub topic: String,
    /// Well-known schema name, e.g. `foxglove.PoseInFrame`.
    pub schema_name: String,
    /// `protobuf`.
    pub schema_encoding: String,
    /// The schema's `FileDescriptorSet` bytes.
    pub schema_data: Vec<u8>,
    /// `protobuf`.
    pub message_encoding: String,
}

/// The channel `topic` of Foxglove message type `T` (schema from the SDK).
pub(crate) fn channel<T: Encode>(topic: &str) -> FoxgloveChannel {
    let (schema_name, schema_encoding, schema_data) = match T::get_schema() {
        Some(s) => (s.name, s.encoding, s.data.into_owned()),
        None => (String::new(), String::new(), Vec::new()),
    };
    FoxgloveChannel {
        topic: topic.to_string(),
        schema_name,
        schema_encoding,
        schema_data,
        message_encoding: T::get_message_encoding(),
    }
}

/// Body frame of vehicle `v` (child of `world`, from its State).
pub(crate) fn body_frame(v: u32) -> String {
    format!("v{v}/body")
}

/// Sensor frame of vehicle `v` (child of `world`, from its clouds' headers).
pub(crate) fn camera_frame(v: u32) -> String {
    format!("v{v}/camera")
}

/// The raw channel a message of `kind` (of `vehicle`) is recorded on, as in the MCAP
/// file: `/v0/state`, `/swarm/state`, `/events` (a run event), …
pub(crate) fn raw_topic(
    kind: aviary_interfaces::topics::TopicKind,
    vehicle: Option<u32>,
) -> String {
    use aviary_interfaces::topics::TopicKind;
    let pattern = match (kind, vehicle) {
        (TopicKind::Events, None) => "events",
        _ => kind.spec().pattern,
    };
    match vehicle {
        Some(v) => format!("/{}", pattern.replace("{v}", &v.to_string())),
        None => format!("/{pattern}"),
    }
}
