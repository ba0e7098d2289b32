//! Checks on recorded message streams: encodings, channel sets, periodic streams
//! (rate, frame contiguity, sequence numbers, stamps).

use std::collections::BTreeSet;

use aviary_interfaces::msgs::{Header, Stamped};

use super::recording::Recording;

/// Frame length of the shipped scenarios (physics_hz = 1000) [ns].
pub const DT_NS: u64 = 1_000_000;

/// Every raw Aviary channel of the recording carries CDR with a `ros2msg` schema (the
/// `/foxglove/...` channels carry protobuf; tests/e2e/foxglove_channels.rs checks them).
pub fn assert_ros2_cdr(rec: &Recording) {
    let mut bad = BTreeSet::new();
    for m in rec
        .messages
        .iter()
        .filter(|m| !m.topic.starts_with("/foxglove/"))
    {
        if m.message_encoding != "cdr" || m.schema_encoding.as_deref() != Some("ros2msg") {
            bad.insert(format!(
                "{}: message encoding `{}`, schema encoding {:?}",
                m.topic, m.message_encoding, m.schema_encoding
            ));
        }
    }
    assert!(bad.is_empty(), "channels not ros2msg/cdr: {bad:#?}");
}

/// Every topic of `expected` has at least one recorded message.
pub fn assert_channels(rec: &Recording, expected: &[String]) {
    let counts = rec.counts();
    let missing: Vec<_> = expected
        .iter()
        .filter(|t| !counts.contains_key(t.as_str()))
        .collect();
    assert!(
        missing.is_empty(),
        "channels missing from the recording: {missing:?}; recorded: {counts:?}"
    );
}

/// The per-vehicle channels of vehicle `v`.
pub fn vehicle_channels(v: u32) -> Vec<String> {
    [
        "state",
        "cloud",
        "perception",
        "reference",
        "command",
        "events",
    ]
    .iter()
    .map(|c| format!("/v{v}/{c}"))
    .collect()
}

/// A periodic stream: one message every `period` frames of a `frames`-frame run (±1),
/// frames contiguous multiples of `period`, `seq` 0, 1, 2, …, `stamp_ns` the frame's
/// sim time, `vehicle` as given.
pub fn assert_periodic(topic: &str, headers: &[Header], period: u64, frames: u64, vehicle: u32) {
    let expected = frames as f64 / period as f64;
    assert!(
        (headers.len() as f64 - expected).abs() <= 1.0,
        "{topic}: {} messages, expected one per {period} frames of {frames} = {expected:.1} (±1)",
        headers.len()
    );
    for (i, h) in headers.iter().enumerate() {
        let around = || {
            let lo = i.saturating_sub(2);
            let hi = (i + 3).min(headers.len());
            headers[lo..hi]
                .iter()
                .map(|h| format!("(frame {}, seq {})", h.frame, h.seq))
                .collect::<Vec<_>>()
                .join(" ")
        };
        assert_eq!(
            h.seq,
            i as u64,
            "{topic}: message #{i} has seq {}; around it: {}",
            h.seq,
            around()
        );
        assert_eq!(
            h.frame % period,
            0,
            "{topic}: message #{i} at frame {}, not a multiple of {period}",
            h.frame
        );
        if i > 0 {
            assert_eq!(
                h.frame,
                headers[i - 1].frame + period,
                "{topic}: frame gap before message #{i}; around it: {}",
                around()
            );
        }
        assert_eq!(
            h.stamp_ns,
            h.frame * DT_NS,
            "{topic}: message #{i} at frame {} stamped {} ns",
            h.frame,
            h.stamp_ns
        );
        assert_eq!(
            h.vehicle, vehicle,
            "{topic}: message #{i} names vehicle {}",
            h.vehicle
        );
    }
}

/// The headers of a decoded stream.
pub fn headers<T: Stamped>(messages: &[T]) -> Vec<Header> {
    messages.iter().map(|m| *m.header()).collect()
}
