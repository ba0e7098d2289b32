//! The streamed consensus resim (`swarm_compare`) on small swarm recordings written
//! the way the recorder writes them, in a file order each test chooses: the recorded
//! outputs are what the in-process runner's consensus processes published for the
//! ch8 n = 4 case (5 s, lag bound 10 frames), split into parts unlike the processes'.

use std::collections::BTreeMap;
use std::path::PathBuf;

use aviary_interfaces::msgs::{
    AccelerationCommand, AgentState, Beacon, FlockingState, Header, SwarmHeader, RUN_LEVEL,
};
use aviary_interfaces::schema::Schema;
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::zero_copy::{from_bytes, PlainOldDataWithoutPadding};
use aviary_recorder::{encode_slice_cdr, slice_schema_text, ChannelSpec, McapRecorder};

use super::*;
use crate::in_process::InProcessGroup;

const N4: &str = include_str!("../../../../sim/scenarios/ch8_n4_obstacle.toml");
const DEFAULT: &str = include_str!("../../../../sim/scenarios/default.toml");

/// The n = 4 case cut to 5 s, with a lag bound of 10 frames (a 114-frame window).
fn n4_text() -> String {
    N4.replace("duration_s = 900.0", "duration_s = 5.0")
        .replace("[sim]\n", "[lockstep]\nmax_lag_frames = 10\n\n[sim]\n")
}

/// The swarm rows of a recording, in channel order.
const ROWS: [TopicKind; 4] = [
    TopicKind::SwarmState,
    TopicKind::Beacon,
    TopicKind::Flocking,
    TopicKind::Acceleration,
];

/// One recorded message: (row index in `ROWS`, frame, CDR bytes).
type Msg = (usize, u64, Vec<u8>);

/// A frame's elements per row, by agent.
#[derive(Default, Clone)]
struct Frame {
    stamp_ns: u64,
    rows: [Vec<Vec<u8>>; 4],
}

/// What the in-process consensus processes published, by frame.
fn published() -> BTreeMap<u64, Frame> {
    let sc = Scenario::from_toml_str(&n4_text(), "n4.toml").expect("valid variant");
    let trace = InProcessGroup::new(&sc)
        .and_then(InProcessGroup::run)
        .expect("in-process run");
    let sch = aviary_interfaces::schedule::Schedule::new(&sc);
    let mut frames: BTreeMap<u64, Frame> = BTreeMap::new();
    for m in &trace.messages {
        let Some(row) = ROWS.iter().position(|k| *k == m.kind) else {
            continue;
        };
        let f = frames.entry(m.frame).or_default();
        f.stamp_ns = sch.stamp_ns(m.frame);
        assert_eq!(
            f.rows[row].len(),
            m.vehicle as usize,
            "elements in agent order"
        );
        f.rows[row].push(m.bytes.clone());
    }
    assert!(frames.len() >= 50, "{} frames", frames.len());
    frames
}

/// The CDR bytes of a part `[first, first + count)` of row `row` of frame `frame`.
fn part(row: usize, frame: u64, f: &Frame, first: u32, count: u32, total: u32) -> Vec<u8> {
    fn encode<E: PlainOldDataWithoutPadding>(h: &SwarmHeader, raw: &[Vec<u8>]) -> Vec<u8> {
        let elements: Vec<E> = raw
            .iter()
            .map(|b| from_bytes(b).expect("element"))
            .collect();
        let mut out = Vec::new();
        encode_slice_cdr(h, &elements, &mut out);
        out
    }
    let h = SwarmHeader::part(
        Header::new(RUN_LEVEL, frame, f.stamp_ns, 0),
        first,
        count,
        total,
    );
    let raw = &f.rows[row][first as usize..(first + count) as usize];
    match ROWS[row] {
        TopicKind::SwarmState => encode::<AgentState>(&h, raw),
        TopicKind::Beacon => encode::<Beacon>(&h, raw),
        TopicKind::Flocking => encode::<FlockingState>(&h, raw),
        _ => encode::<AccelerationCommand>(&h, raw),
    }
}

/// Every frame's outputs as two parts (agents 0–2, 3) written before its whole state
/// slice, the parts in reverse row order: nothing like the processes' order.
fn odd_order(frames: &BTreeMap<u64, Frame>) -> Vec<Msg> {
    let mut msgs = Vec::new();
    for (&k, f) in frames {
        for row in (1..4).rev() {
            if f.rows[row].is_empty() {
                continue;
            }
            msgs.push((row, k, part(row, k, f, 3, 1, 4)));
            msgs.push((row, k, part(row, k, f, 0, 3, 4)));
        }
        msgs.push((0, k, part(0, k, f, 0, 4, 4)));
    }
    msgs
}

/// Writes `msgs` in this order, with the recorder's channel and run metadata.
fn write(name: &str, text: &str, msgs: &[Msg]) -> PathBuf {
    let path = std::env::temp_dir().join(format!(
        "aviary-resim-swarm-{}-{name}.mcap",
        std::process::id()
    ));
    let mut w = McapRecorder::create(&path).expect("create test MCAP");
    let meta = BTreeMap::from([
        ("run".to_string(), "unit".to_string()),
        (SCENARIO_KEY.to_string(), text.to_string()),
    ]);
    w.metadata(RUN_METADATA, meta).expect("metadata");
    let ids: Vec<u16> = ROWS
        .iter()
        .map(|k| {
            let spec = k.spec();
            let slice = spec.slice.expect("a slice row");
            w.add_channel(&ChannelSpec {
                topic: format!("/{}", spec.pattern),
                schema_name: slice.message.to_string(),
                schema_text: slice_schema_text(k.schema(), &slice),
                type_name: format!(
                    "[{}] + {}",
                    spec.type_name(),
                    SwarmHeader::schema().type_name
                ),
                layout_hash: spec.layout_hash(),
            })
            .expect("channel")
        })
        .collect();
    let sch_dt_ns = 10_000_000; // 100 Hz frames
    for (i, (row, frame, bytes)) in msgs.iter().enumerate() {
        w.write(ids[*row], i as u64, frame * sch_dt_ns, bytes)
            .expect("write");
    }
    w.finish().expect("finish");
    path
}

fn consensus(path: &std::path::Path) -> Result<ResimReport, ResimError> {
    resim(&ResimArgs::new(path, ResimService::Consensus))
}

#[test]
fn outputs_in_any_file_order_and_parts_are_matched_with_their_frames() {
    let frames = published();
    let path = write("odd", &n4_text(), &odd_order(&frames));
    let report = consensus(&path).expect("resim");
    let text = report.to_string();
    assert!(report.identical(), "{text}");
    let steps = frames.values().filter(|f| !f.rows[3].is_empty()).count() as u64;
    assert_eq!(report.inputs, frames.len() as u64, "{text}");
    assert_eq!(report.outputs_identical(), 3 * 4 * steps, "{text}");
    assert_eq!(report.frames_compared, 4 * steps, "{text}");
    assert!(
        text.contains("/swarm/acceleration (4 agents): "),
        "one line per swarm topic\n{text}"
    );
    let _ = std::fs::remove_file(path);
}

#[test]
fn one_changed_element_is_the_one_divergence_found() {
    let mut frames = published();
    let k = *frames.keys().nth(20).expect("frame 20");
    let f = frames.get_mut(&k).expect("frame");
    let mut rec: FlockingState = from_bytes(&f.rows[2][2]).expect("a law record");
    rec.potential += 1.0;
    f.rows[2][2] = aviary_interfaces::zero_copy::as_bytes(&rec).to_vec();
    let path = write("changed", &n4_text(), &odd_order(&frames));
    let report = consensus(&path).expect("resim");
    let text = report.to_string();
    assert_eq!(report.divergent_outputs, 1, "{text}");
    let d = report.first_divergence().expect("a divergence");
    assert_eq!((d.frame, d.vehicle, d.topic), (k, 2, OutputTopic::Flocking));
    let DivergenceKind::Fields(fields) = &d.kind else {
        panic!("{d:?}");
    };
    assert_eq!(fields.len(), 1, "{fields:?}");
    assert_eq!(fields[0].field, "potential");
    assert!(
        text.starts_with(&format!(
            "first divergence at frame {k} (t = {:.3} s), agent 2, topic /swarm/flocking: potential: ",
            k as f64 * 0.01
        )),
        "{text}"
    );
    let _ = std::fs::remove_file(path);
}

#[test]
fn a_missing_element_is_found_and_one_written_too_late_is_refused() {
    let frames = published();
    let k = *frames.keys().nth(10).expect("frame 10");
    let mut msgs = odd_order(&frames);
    // Agent 3's command of frame k is the part (3, k, [3, +1)).
    let at = msgs
        .iter()
        .position(|(row, frame, _)| *row == 3 && *frame == k)
        .expect("agent 3's command part");
    let late = msgs.remove(at);
    let path = write("missing", &n4_text(), &msgs);
    let report = consensus(&path).expect("resim");
    let text = report.to_string();
    assert_eq!(report.divergent_outputs, 1, "{text}");
    let d = report.first_divergence().expect("a divergence");
    assert_eq!(
        (d.frame, d.vehicle, d.topic, &d.kind),
        (
            k,
            3,
            OutputTopic::Acceleration,
            &DivergenceKind::ExtraInResim
        ),
        "{text}"
    );

    // The same element at the end of the file: over 114 frames after its states.
    msgs.push(late);
    let path2 = write("late", &n4_text(), &msgs);
    let err = consensus(&path2).expect_err("a late element");
    assert!(
        matches!(&err, ResimError::LateOutput { channel, frame, .. }
            if channel == "/swarm/acceleration" && *frame == k),
        "{err}"
    );
    for p in [path, path2] {
        let _ = std::fs::remove_file(p);
    }
}

#[test]
fn a_recording_cut_short_leaves_its_last_produced_frame_uncompared() {
    let frames = published();
    let last = *frames.keys().last().expect("frames");
    let msgs: Vec<Msg> = odd_order(&frames)
        .into_iter()
        .filter(|(row, frame, _)| *row == 0 || *frame != last)
        .collect();
    let path = write("cut", &n4_text(), &msgs);
    let report = consensus(&path).expect("resim");
    let text = report.to_string();
    assert!(report.identical(), "{text}");
    let after: u64 = report.topics.values().map(|s| s.after_end).sum();
    assert_eq!(after, 3 * 4, "{text}");
    assert!(text.contains(", 4 after the recording's end"), "{text}");
    let _ = std::fs::remove_file(path);
}

#[test]
fn a_slice_of_another_swarm_and_a_single_vehicle_run_are_refused() {
    let frames = published();
    let (k, f) = frames.iter().next().expect("frame 0");
    let mut msgs = odd_order(&frames);
    msgs.insert(0, (0, *k, part(0, *k, f, 0, 3, 3)));
    let path = write("other", &n4_text(), &msgs);
    let err = consensus(&path).expect_err("a 3-agent slice");
    assert!(
        matches!(&err, ResimError::SwarmSlice { channel, .. } if channel == "/swarm/state"),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("part [0, +3) of 3 with 3 elements, the scenario has 4 agents"),
        "{err}"
    );

    let path2 = write("single", DEFAULT, &[]);
    let err = consensus(&path2).expect_err("no consensus role");
    assert!(
        matches!(err, ResimError::Consensus(ConsensusGroupError::NotASwarm)),
        "{err}"
    );
    assert_eq!(
        err.to_string(),
        "the scenario has no consensus role (no `[consensus]` table)"
    );
    for p in [path, path2] {
        let _ = std::fs::remove_file(p);
    }
}
