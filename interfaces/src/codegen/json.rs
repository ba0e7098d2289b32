//! A JSON description of every message layout and slice topic, for tools in other
//! languages (and the Python layout check, `scripts/check_python_msgs.py`).
//!
//! Layout hashes are 64-bit, beyond the integers JSON readers such as JavaScript hold
//! exactly, so they are written as strings: decimal (`layout_hash`) and hex
//! (`layout_hash_hex`).

use serde::Serialize;

use super::{one_paragraph, ordered_schemas, slice_topics};
use crate::schema::{FieldSchema, MessageSchema};

/// The whole document.
#[derive(Serialize)]
struct Document {
    generator: &'static str,
    /// ROS 2 package name used in the `type` of nested fields.
    package: &'static str,
    messages: Vec<Message>,
    slices: Vec<Slice>,
}

/// One message type.
#[derive(Serialize)]
struct Message {
    /// iceoryx2 type name, e.g. `aviary::State`.
    type_name: &'static str,
    /// Short name, e.g. `State` (the Python class name).
    name: &'static str,
    /// ros2msg schema name, e.g. `aviary_msgs/msg/State`.
    ros2_name: String,
    size: usize,
    align: usize,
    /// `MessageSchema::layout_hash`, decimal.
    layout_hash: String,
    /// The same, `0x` + 16 hex digits.
    layout_hash_hex: String,
    doc: String,
    fields: Vec<Field>,
}

/// One field.
#[derive(Serialize)]
struct Field {
    name: &'static str,
    offset: usize,
    size: usize,
    /// ros2msg type, e.g. `float64[3]`, `aviary_msgs/Header`.
    #[serde(rename = "type")]
    ty: String,
    unit: &'static str,
    doc: String,
}

/// A slice topic.
#[derive(Serialize)]
struct Slice {
    name: &'static str,
    /// Relative to `aviary/<run>/`; `{vehicle}` is the vehicle index.
    topic: &'static str,
    /// iceoryx2 type name of one element (the payload is `[element]`).
    element: &'static str,
    /// iceoryx2 type name of the user header.
    user_header: &'static str,
    doc: &'static str,
}

impl From<&'static MessageSchema> for Message {
    fn from(s: &'static MessageSchema) -> Self {
        let hash = s.layout_hash();
        Message {
            type_name: s.type_name,
            name: s.short_name(),
            ros2_name: s.ros2_schema_name(),
            size: s.size,
            align: s.align,
            layout_hash: hash.to_string(),
            layout_hash_hex: format!("0x{hash:016x}"),
            doc: one_paragraph(s.doc),
            fields: s.fields.iter().map(Field::from).collect(),
        }
    }
}

impl From<&FieldSchema> for Field {
    fn from(f: &FieldSchema) -> Self {
        Field {
            name: f.name,
            offset: f.offset,
            size: f.size,
            ty: f.ty.ros2_name(),
            unit: f.unit,
            doc: one_paragraph(f.doc),
        }
    }
}

/// Pretty-printed JSON of every message schema (nested messages first) and the slice
/// topics (`aviary interfaces --json`).
pub fn json_schemas() -> String {
    let doc = Document {
        generator: "aviary interfaces --json",
        package: "aviary_msgs",
        messages: ordered_schemas().into_iter().map(Message::from).collect(),
        slices: slice_topics()
            .into_iter()
            .map(|t| Slice {
                name: t.name,
                topic: t.topic,
                element: t.element.type_name,
                user_header: t.user_header.type_name,
                doc: t.doc,
            })
            .collect(),
    };
    let mut text = serde_json::to_string_pretty(&doc)
        .expect("plain structs of strings and integers always serialize");
    text.push('\n');
    text
}
