//! Schemas describe the real layouts; hashes change when a layout changes.

use aviary_interfaces::msgs::{all_schemas, AttitudeThrust, CloudHeader, Header, State};
use aviary_interfaces::schema::{ros2msg_text, MessageSchema, Schema};

#[test]
fn field_offsets_and_sizes_tile_the_struct_without_gaps() {
    for s in all_schemas() {
        let mut end = 0;
        for f in &s.fields {
            assert_eq!(
                f.offset, end,
                "{}: field {} starts at {}, previous ended at {end}",
                s.type_name, f.name, f.offset
            );
            end = f.offset + f.size;
        }
        assert_eq!(
            end, s.size,
            "{}: fields end at {end}, size is {}",
            s.type_name, s.size
        );
        assert!(
            s.type_name.starts_with("aviary::"),
            "explicit type name: {}",
            s.type_name
        );
    }
}

#[test]
fn every_message_starts_with_the_header() {
    for s in all_schemas() {
        // Element types nested in messages or slices, not messages (a slice's
        // header carries the `Header`).
        if matches!(
            s.short_name(),
            "Header"
                | "Point"
                | "FittedEllipsoid"
                | "AgentState"
                | "Beacon"
                | "AccelerationCommand"
                | "FlockingState"
        ) {
            continue;
        }
        let first = &s.fields[0];
        assert_eq!((first.name, first.offset), ("header", 0), "{}", s.type_name);
        assert_eq!(first.size, size_of::<Header>());
    }
}

#[test]
fn layout_hash_changes_with_the_layout() {
    let state = State::schema();
    let mut renamed: MessageSchema = state.clone();
    renamed.fields[1].name = "pos";
    let mut moved = state.clone();
    moved.fields[2].offset += 8;
    assert_ne!(state.layout_hash(), renamed.layout_hash());
    assert_ne!(state.layout_hash(), moved.layout_hash());
    assert_eq!(
        state.layout_hash(),
        State::schema().layout_hash(),
        "deterministic"
    );
    // Distinct types have distinct hashes.
    let hashes: std::collections::BTreeSet<u64> =
        all_schemas().iter().map(|s| s.layout_hash()).collect();
    assert_eq!(hashes.len(), all_schemas().len());
}

#[test]
fn ros2msg_text_lists_fields_and_nested_definitions() {
    let text = ros2msg_text(AttitudeThrust::schema());
    assert!(
        text.starts_with("aviary_msgs/Header header\nfloat64 thrust  # [N]\nfloat64[4] attitude\n"),
        "{text}"
    );
    assert!(
        text.contains("\nMSG: aviary_msgs/Header\nuint64 stamp_ns  # [ns]\n"),
        "{text}"
    );
    assert_eq!(
        CloudHeader::schema().ros2_schema_name(),
        "aviary_msgs/msg/CloudHeader"
    );
}
