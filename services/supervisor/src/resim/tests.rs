//! `resim()` end to end on small recordings written the way the recorder writes them
//! (its writer, run metadata and channel metadata): what is compared, what is found,
//! and what is refused with which error.

use std::collections::BTreeMap;
use std::path::PathBuf;

use aviary_interfaces::msgs::{Header, Perception, State, TrajectoryReference};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::schedule::Schedule;
use aviary_interfaces::schema::{ros2msg_text, MessageSchema, Schema};
use aviary_interfaces::zero_copy::PlainOldDataWithoutPadding;
use aviary_planning::node::PlanningNode;
use aviary_recorder::{encode_cdr, ChannelSpec, McapRecorder};

use super::*;

const DEFAULT: &str = include_str!("../../../../sim/scenarios/default.toml");

/// One channel of a test recording: its messages as `(log time, CDR bytes)`.
pub(super) struct TestChannel {
    topic: &'static str,
    schema: &'static MessageSchema,
    /// The channel's `aviary.type_name` (the schema's unless a test changes it).
    type_name: &'static str,
    pub(super) layout_hash: u64,
    messages: Vec<(u64, Vec<u8>)>,
}

impl TestChannel {
    pub(super) fn of<T: Schema + PlainOldDataWithoutPadding>(
        topic: &'static str,
        msgs: &[T],
        stamp: impl Fn(&T) -> u64,
    ) -> Self {
        let messages = msgs
            .iter()
            .map(|m| {
                let mut buf = Vec::new();
                encode_cdr(m, &mut buf);
                (stamp(m), buf)
            })
            .collect();
        TestChannel {
            topic,
            schema: T::schema(),
            type_name: T::schema().type_name,
            layout_hash: T::schema().layout_hash(),
            messages,
        }
    }
}

/// Writes a recording the way the recorder does (its writer, metadata, channel
/// metadata), with `meta` as the `aviary.run` record.
pub(super) fn write_mcap(name: &str, meta: Option<&str>, channels: &[TestChannel]) -> PathBuf {
    let path = std::env::temp_dir().join(format!(
        "aviary-resim-unit-{}-{name}.mcap",
        std::process::id()
    ));
    let mut w = McapRecorder::create(&path).expect("create test MCAP");
    if let Some(text) = meta {
        let pairs = BTreeMap::from([
            ("run".to_string(), "unit".to_string()),
            (SCENARIO_KEY.to_string(), text.to_string()),
        ]);
        w.metadata(RUN_METADATA, pairs).expect("metadata");
    }
    let mut all = Vec::new();
    for c in channels {
        let id = w
            .add_channel(&ChannelSpec {
                topic: c.topic.to_string(),
                schema_name: c.schema.ros2_schema_name(),
                schema_text: ros2msg_text(c.schema),
                type_name: c.type_name.to_string(),
                layout_hash: c.layout_hash,
            })
            .expect("channel");
        all.extend(c.messages.iter().map(|(t, b)| (*t, id, b.clone())));
    }
    all.sort_by_key(|(t, id, _)| (*t, *id));
    for (i, (t, id, b)) in all.iter().enumerate() {
        w.write(*id, i as u64, *t, b).expect("write");
    }
    w.finish().expect("finish");
    path
}

/// A hovering vehicle's states (frames 0..=60) and perceptions without obstacle,
/// and what the planning node makes of them.
fn hover() -> (Vec<State>, Vec<Perception>, Vec<TrajectoryReference>) {
    let sc = Scenario::from_toml_str(DEFAULT, "default.toml").expect("valid default");
    let sch = Schedule::new(&sc);
    let start = sc.vehicles[0].start;
    let states: Vec<State> = (0..=60)
        .step_by(sch.state_period as usize)
        .map(|f| State {
            header: Header::new(0, f, sch.stamp_ns(f), 0),
            position: start,
            attitude: [1.0, 0.0, 0.0, 0.0],
            clearance: f64::INFINITY,
            ..Default::default()
        })
        .collect();
    let perceptions: Vec<Perception> = (0..=60)
        .step_by(sch.camera_period(0) as usize)
        .map(|f| Perception {
            header: Header::new(0, f, sch.stamp_ns(f), 0),
            distance: f64::INFINITY,
            ..Default::default()
        })
        .collect();
    let mut node = PlanningNode::new(&sc).expect("valid strategy");
    let mut refs = Vec::new();
    for f in 0..=60 {
        if let Some(st) = states.iter().find(|x| x.header.frame == f) {
            node.push_state(0, *st).expect("vehicle 0");
        }
        if let Some(p) = perceptions.iter().find(|x| x.header.frame == f) {
            node.push_perception(0, *p).expect("vehicle 0");
        }
        while let Some(o) = node.next_output(0).expect("step") {
            refs.push(o.reference);
        }
    }
    (states, perceptions, refs)
}

fn inputs(states: &[State], perceptions: &[Perception]) -> Vec<TestChannel> {
    vec![
        TestChannel::of("/v0/state", states, |m| m.header.stamp_ns),
        TestChannel::of("/v0/perception", perceptions, |m| m.header.stamp_ns),
    ]
}

#[test]
fn a_recording_is_compared_up_to_its_last_output_and_changes_are_found() {
    let (states, perceptions, refs) = hover();
    assert_eq!(refs.len(), 7, "frames 0, 10, …, 60");
    // The recorder stopped after frame 40's reference; frame 20's was lost and
    // frame 30's recorded with another a_r.
    let mut recorded: Vec<TrajectoryReference> = refs
        .iter()
        .filter(|r| r.header.frame <= 40)
        .copied()
        .collect();
    recorded.retain(|r| r.header.frame != 20);
    recorded[2].acceleration[1] += 0.25;
    for (i, r) in recorded.iter_mut().enumerate() {
        r.header.seq = i as u64;
    }
    let mut channels = inputs(&states, &perceptions);
    channels.push(TestChannel::of("/v0/reference", &recorded, |m| {
        m.header.stamp_ns
    }));
    let path = write_mcap("truncated", Some(DEFAULT), &channels);
    let mut args = ResimArgs::new(&path, ResimService::Planning);
    args.max_report = 1;
    let report = resim(&args).expect("resim");
    args.max_report = 10;
    let full = resim(&args).expect("resim").to_string();
    let _ = std::fs::remove_file(&path);

    let text = report.to_string();
    let s = report.topics[&(0, OutputTopic::Reference)];
    assert_eq!(
        (
            s.compared,
            s.identical,
            s.divergent,
            s.missing,
            s.extra,
            s.after_end
        ),
        (4, 3, 1, 0, 1, 2),
        "{text}"
    );
    assert_eq!(report.divergent_outputs, 2, "{text}");
    assert_eq!(report.divergences.len(), 1, "--max-report 1");
    assert!(
        text.starts_with("first divergence at frame 20 (t = 0.020 s), vehicle 0, topic /v0/reference: produced by the resim, not in the recording"),
        "{text}"
    );
    assert!(!text.contains("frame 30"), "only one listed:\n{text}");
    assert!(
        full.contains(
            "  frame 30 (t = 0.030 s), vehicle 0, /v0/reference:\n    acceleration[1]: recorded"
        ),
        "{full}"
    );
}

#[test]
fn a_changed_layout_is_an_error_naming_the_type() {
    let (states, perceptions, _) = hover();
    let mut channels = inputs(&states, &perceptions);
    channels[0].layout_hash ^= 1;
    let path = write_mcap("layout", Some(DEFAULT), &channels);
    let err = resim(&ResimArgs::new(&path, ResimService::Planning));
    let _ = std::fs::remove_file(&path);
    match err {
        Err(e @ ResimError::LayoutMismatch { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("`aviary::State`") && msg.contains("/v0/state"),
                "{msg}"
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_input_is_refused() {
    let (states, perceptions, _) = hover();
    let path = write_mcap("nometa", None, &inputs(&states, &perceptions));
    let no_meta = resim(&ResimArgs::new(&path, ResimService::Control));
    let _ = std::fs::remove_file(&path);
    assert!(
        matches!(no_meta, Err(ResimError::NoScenario { .. })),
        "{no_meta:?}"
    );

    let mut args = ResimArgs::new("/nonexistent/x.mcap", ResimService::Control);
    assert!(matches!(resim(&args), Err(ResimError::Read { .. })));
    args.tolerance = -1.0;
    assert!(matches!(resim(&args), Err(ResimError::Tolerance(_))));
}

#[test]
fn a_channel_of_another_type_is_refused_naming_both_types() {
    let (states, perceptions, _) = hover();
    let mut channels = inputs(&states, &perceptions);
    channels[1].type_name = "aviary::State";
    let path = write_mcap("type", Some(DEFAULT), &channels);
    let err = resim(&ResimArgs::new(&path, ResimService::Planning));
    let _ = std::fs::remove_file(&path);
    match err {
        Err(e @ ResimError::TypeMismatch { .. }) => assert_eq!(
            e.to_string(),
            format!(
                "recording {}: channel `/v0/perception` carries `aviary::State`, expected \
                 `aviary::Perception`",
                path.display()
            )
        ),
        other => panic!("{other:?}"),
    }
}

#[test]
fn only_the_channels_a_service_reads_are_checked() {
    let (states, perceptions, _) = hover();
    let mut channels = inputs(&states, &perceptions);
    channels[1].layout_hash ^= 1;
    let path = write_mcap("unread", Some(DEFAULT), &channels);
    let control = resim(&ResimArgs::new(&path, ResimService::Control));
    let planning = resim(&ResimArgs::new(&path, ResimService::Planning));
    let _ = std::fs::remove_file(&path);
    // Control is not fed perceptions: it runs on the states alone.
    let report = control.expect("control ignores /v0/perception");
    assert_eq!(report.inputs, states.len() as u64);
    assert!(
        matches!(&planning, Err(ResimError::LayoutMismatch { channel, .. }) if channel == "/v0/perception"),
        "{planning:?}"
    );
}

#[test]
fn a_vehicle_the_scenario_lacks_and_an_undecodable_message_are_refused() {
    let (states, perceptions, _) = hover();
    let mut channels = inputs(&states, &perceptions);
    channels.push(TestChannel::of("/v1/state", &states[..1], |m| {
        m.header.stamp_ns
    }));
    let path = write_mcap("vehicle", Some(DEFAULT), &channels);
    let err = resim(&ResimArgs::new(&path, ResimService::Planning));
    let _ = std::fs::remove_file(&path);
    match err {
        Err(e @ ResimError::NoSuchVehicle { .. }) => assert_eq!(
            e.to_string(),
            format!(
                "recording {}: channel `/v1/state` is for vehicle 1, the scenario has 1 \
                 vehicle(s)",
                path.display()
            )
        ),
        other => panic!("{other:?}"),
    }

    let mut channels = inputs(&states, &perceptions);
    channels[0].messages[2].1.truncate(40);
    let path = write_mcap("decode", Some(DEFAULT), &channels);
    let err = resim(&ResimArgs::new(&path, ResimService::Control));
    let _ = std::fs::remove_file(&path);
    match err {
        Err(e @ ResimError::Decode { .. }) => assert_eq!(
            e.to_string(),
            format!(
                "recording {}: a message on `/v0/state` does not decode as `aviary::State` \
                 (40 bytes)",
                path.display()
            )
        ),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_file_that_is_not_mcap_is_refused_as_such() {
    let path = std::env::temp_dir().join(format!(
        "aviary-resim-unit-{}-text.mcap",
        std::process::id()
    ));
    std::fs::write(&path, "not an MCAP file").expect("write test file");
    let err = resim(&ResimArgs::new(&path, ResimService::Planning));
    let _ = std::fs::remove_file(&path);
    match err {
        Err(e @ ResimError::Mcap { .. }) => {
            let msg = e.to_string();
            let prefix = format!("recording {} is not a readable MCAP file: ", path.display());
            assert!(msg.starts_with(&prefix), "{msg}");
        }
        other => panic!("{other:?}"),
    }
}
