//! Reading an Aviary recording back: its run metadata (the effective scenario), its
//! channels checked against this build's message layouts, and its messages in the
//! order they happened (sim time, then causal order within a frame).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use aviary_interfaces::scenario::{Scenario, ScenarioError};
use aviary_interfaces::topics::{parse_relative, RelativeTopic, TopicKind, TABLE};

/// A recording could not be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingError {
    #[error("cannot read recording {path}: {message}")]
    Read { path: String, message: String },
    #[error("recording {path} has no `aviary.run` metadata (not an Aviary recording?)")]
    NoMetadata { path: String },
    #[error("recording {path}: its scenario does not load in this build: {source}")]
    Scenario {
        path: String,
        #[source]
        source: ScenarioError,
    },
    #[error(
        "recording {path}: channel `{channel}` was recorded with layout {recorded} of \
         `{type_name}`, this build's layout is {current}: the message type changed since \
         (fields renamed, retyped, moved or added); replay it with the build that recorded it"
    )]
    LayoutChanged {
        path: String,
        channel: String,
        type_name: String,
        recorded: String,
        current: String,
    },
    #[error("recording {path}: channel `{channel}` has no `aviary.layout_hash` metadata")]
    NoLayout { path: String, channel: String },
    #[error("recording {path}: channel `{channel}` is for vehicle {vehicle}, the scenario has {vehicles}")]
    NoSuchVehicle {
        path: String,
        channel: String,
        vehicle: u32,
        vehicles: usize,
    },
}

/// One recorded message.
#[derive(Debug, Clone)]
pub struct RecordedMessage {
    /// Recording channel (`/v0/state`).
    pub channel: String,
    pub topic: RelativeTopic,
    /// Sim time [ns].
    pub log_time: u64,
    /// CDR bytes (4-byte encapsulation header + payload).
    pub data: Vec<u8>,
}

/// A loaded recording.
#[derive(Debug)]
pub struct Recording {
    pub path: PathBuf,
    /// The `aviary.run` metadata (run, seed, scenario_toml, …).
    pub meta: BTreeMap<String, String>,
    /// The effective scenario the run used.
    pub scenario: Scenario,
    pub scenario_text: String,
    /// Every message of a known Aviary channel, in playing order.
    pub messages: Vec<RecordedMessage>,
    /// Channels with their message counts.
    pub channels: BTreeMap<String, u64>,
}

/// Causal order of messages of the same frame (as the lockstep produces them): the
/// order of the topic table's rows.
fn rank(kind: TopicKind) -> usize {
    TABLE
        .iter()
        .position(|s| s.kind == kind)
        .unwrap_or(TABLE.len())
}

/// Layout hash this build expects on a channel of `kind`.
pub fn expected_layout(kind: TopicKind) -> u64 {
    kind.spec().layout_hash()
}

/// Name of the metadata record the recorder writes (run, seed, scenario_toml, …).
pub const RUN_METADATA: &str = "aviary.run";

/// The recording's [`RUN_METADATA`] record, if it has one.
pub fn run_metadata(bytes: &[u8]) -> Result<Option<BTreeMap<String, String>>, mcap::McapError> {
    for rec in mcap::read::LinearReader::new(bytes)? {
        if let mcap::records::Record::Metadata(m) = rec? {
            if m.name == RUN_METADATA {
                return Ok(Some(m.metadata));
            }
        }
    }
    Ok(None)
}

impl Recording {
    /// Reads `path`; `keep(channel)` selects the channels whose messages are kept
    /// (layouts are checked for every kept channel).
    pub fn load(path: &Path, keep: impl Fn(&str) -> bool) -> Result<Recording, RecordingError> {
        let p = path.display().to_string();
        let read_err = |message: String| RecordingError::Read {
            path: p.clone(),
            message,
        };
        let bytes = std::fs::read(path).map_err(|e| read_err(e.to_string()))?;
        let meta = run_metadata(&bytes)
            .map_err(|e| read_err(e.to_string()))?
            .ok_or_else(|| RecordingError::NoMetadata { path: p.clone() })?;
        let scenario_text = meta.get("scenario_toml").cloned().unwrap_or_default();
        let scenario = Scenario::from_toml_str(&scenario_text, &format!("{p} (recorded scenario)"))
            .map_err(|source| RecordingError::Scenario {
                path: p.clone(),
                source,
            })?;

        let mut checked: BTreeMap<u16, Option<RelativeTopic>> = BTreeMap::new();
        let mut messages = Vec::new();
        let mut channels = BTreeMap::new();
        let stream = mcap::MessageStream::new(&bytes).map_err(|e| read_err(e.to_string()))?;
        for m in stream {
            let m = m.map_err(|e| read_err(e.to_string()))?;
            let ch = &m.channel;
            if let std::collections::btree_map::Entry::Vacant(slot) = checked.entry(ch.id) {
                let topic = parse_relative(&ch.topic).filter(|_| keep(&ch.topic));
                if let Some(t) = &topic {
                    Self::check_channel(&p, ch, t, &scenario)?;
                }
                slot.insert(topic);
            }
            *channels.entry(ch.topic.clone()).or_insert(0u64) += 1;
            if let Some(Some(topic)) = checked.get(&ch.id) {
                messages.push(RecordedMessage {
                    channel: ch.topic.clone(),
                    topic: topic.clone(),
                    log_time: m.log_time,
                    data: m.data.into_owned(),
                });
            }
        }
        messages.sort_by_key(|m| (m.log_time, rank(m.topic.kind), m.topic.vehicle));
        Ok(Recording {
            path: path.to_path_buf(),
            meta,
            scenario,
            scenario_text,
            messages,
            channels,
        })
    }

    fn check_channel(
        p: &str,
        ch: &mcap::Channel<'_>,
        t: &RelativeTopic,
        scenario: &Scenario,
    ) -> Result<(), RecordingError> {
        let recorded =
            ch.metadata
                .get("aviary.layout_hash")
                .ok_or_else(|| RecordingError::NoLayout {
                    path: p.to_string(),
                    channel: ch.topic.clone(),
                })?;
        let current = format!("{:016x}", expected_layout(t.kind));
        if *recorded != current {
            return Err(RecordingError::LayoutChanged {
                path: p.to_string(),
                channel: ch.topic.clone(),
                type_name: ch
                    .metadata
                    .get("aviary.type_name")
                    .cloned()
                    .unwrap_or_else(|| t.kind.type_name().to_string()),
                recorded: recorded.clone(),
                current,
            });
        }
        if let Some(v) = t.vehicle {
            if v as usize >= scenario.vehicles.len() {
                return Err(RecordingError::NoSuchVehicle {
                    path: p.to_string(),
                    channel: ch.topic.clone(),
                    vehicle: v,
                    vehicles: scenario.vehicles.len(),
                });
            }
        }
        Ok(())
    }
}
