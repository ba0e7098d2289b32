//! The raw channels the view advertises: one per recorded topic, with the same name,
//! ros2msg schema, CDR encoding and metadata as the recording's channel, so a client
//! decodes the live bytes exactly as it decodes the file.

use std::collections::BTreeMap;

use aviary_interfaces::schema::{ros2msg_text, Schema};
use aviary_interfaces::topics::AnyTopic;
use aviary_interfaces::with_message_type;
use aviary_recorder::slice_schema_text;

/// How a raw topic is advertised.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawChannelSpec {
    /// Channel name, as recorded (`/v0/state`).
    pub topic: String,
    /// Schema name (`aviary_msgs/msg/State`).
    pub schema_name: String,
    /// ros2msg schema text.
    pub schema_text: String,
    /// Channel metadata: the recording's `aviary.type_name` and `aviary.layout_hash`.
    pub metadata: BTreeMap<String, String>,
}

/// Schema encoding of the raw channels.
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// Message encoding of the raw channels (4-byte encapsulation header + the struct).
pub const MESSAGE_ENCODING: &str = "cdr";

/// The advertisement of `topic`.
pub fn raw_channel(topic: &AnyTopic) -> RawChannelSpec {
    let (schema_name, schema_text, type_name) = with_message_type!(topic.kind, T => {
        let s = T::schema();
        (s.ros2_schema_name(), ros2msg_text(s), s.type_name.to_string())
    }, slice E, H => {
        let slice = topic.kind.spec().slice;
        (
            slice.map_or_else(String::new, |s| s.message.to_string()),
            slice.map_or_else(String::new, |s| slice_schema_text(E::schema(), &s)),
            format!("[{}] + {}", E::schema().type_name, H::schema().type_name),
        )
    });
    let metadata = BTreeMap::from([
        ("aviary.type_name".to_string(), type_name),
        (
            "aviary.layout_hash".to_string(),
            format!("{:016x}", topic.kind.spec().layout_hash()),
        ),
    ]);
    RawChannelSpec {
        topic: topic.channel.clone(),
        schema_name,
        schema_text,
        metadata,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::scenario::Scenario;
    use aviary_interfaces::topics::{RunName, TopicKind, Topics};

    #[test]
    fn raw_channels_carry_the_recorded_schema_and_layout() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../sim/scenarios/default.toml"
        );
        let sc = Scenario::from_file(std::path::Path::new(path)).expect("the default scenario");
        let topics = Topics::new(&RunName::new("rawch").unwrap(), &sc);
        let all = topics.all();
        let state = all
            .iter()
            .find(|t| t.kind == TopicKind::State)
            .expect("a state topic");
        let spec = raw_channel(state);
        assert_eq!(spec.topic, "/v0/state");
        assert_eq!(spec.schema_name, "aviary_msgs/msg/State");
        assert!(
            spec.schema_text.contains("float64[3] position"),
            "{}",
            spec.schema_text
        );
        assert_eq!(
            spec.metadata["aviary.layout_hash"],
            format!("{:016x}", TopicKind::State.spec().layout_hash())
        );
        let cloud = all
            .iter()
            .find(|t| t.kind == TopicKind::Cloud)
            .expect("a cloud topic");
        let c = raw_channel(cloud);
        assert_eq!(c.schema_name, "aviary_msgs/msg/PointCloud");
        assert!(c.schema_text.contains("aviary_msgs/Point[] points"));
    }
}
