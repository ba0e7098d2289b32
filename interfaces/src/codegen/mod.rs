//! Code generated from the message schemas, for clients outside Rust: a Python `ctypes`
//! module ([`python_module`], `aviary interfaces --python`) and a JSON description of
//! every layout ([`json_schemas`], `aviary interfaces --json`). Both are derived from
//! [`all_schemas`] and the constants of [`crate::msgs`]; no
//! message is described a second time here.

mod json;
mod python;

pub use json::json_schemas;
pub use python::{python_module, PYTHON_MODULE_FILE};

use crate::msgs::{all_schemas, CloudHeader, Point};
use crate::schema::{MessageSchema, Schema};

/// A slice topic: an iceoryx2 `[element]` payload with a user header.
pub(crate) struct SliceTopic {
    /// Short name (`cloud`).
    pub name: &'static str,
    /// Topic name relative to `aviary/<run>/`, with `{vehicle}` for the vehicle index.
    pub topic: &'static str,
    pub element: &'static MessageSchema,
    pub user_header: &'static MessageSchema,
    pub doc: &'static str,
}

/// The slice topics of a run (see `bus::CloudPublisher`, `topics::Topics::cloud`).
pub(crate) fn slice_topics() -> Vec<SliceTopic> {
    vec![SliceTopic {
        name: "cloud",
        topic: "v{vehicle}/cloud",
        element: Point::schema(),
        user_header: CloudHeader::schema(),
        doc: "Depth-camera point cloud: payload [Point] (element count in the sample \
              header), user header CloudHeader.",
    }]
}

/// Every message schema, each after the messages it nests (so generated code can refer
/// to them), otherwise in [`all_schemas`] order, without duplicates.
pub(crate) fn ordered_schemas() -> Vec<&'static MessageSchema> {
    let mut out: Vec<&'static MessageSchema> = Vec::new();
    for s in all_schemas() {
        for d in s.dependencies().into_iter().chain([s]) {
            if !out.iter().any(|o| o.type_name == d.type_name) {
                out.push(d);
            }
        }
    }
    out
}

/// A schema doc comment as one paragraph: the lines of a `///` block trimmed and joined
/// with single spaces.
pub(crate) fn one_paragraph(doc: &str) -> String {
    doc.split_whitespace().collect::<Vec<_>>().join(" ")
}
