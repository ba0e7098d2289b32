//! Reading an Aviary recording back: its run metadata (the effective scenario), its
//! channels checked against this build's message layouts, and its messages in the
//! order they happened (sim time, then causal order within a frame).

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use aviary_interfaces::scenario::{Scenario, ScenarioError};
use aviary_interfaces::schema::Schema;
use aviary_interfaces::topics::{parse_relative, RelativeTopic, TopicKind, TABLE};
use aviary_interfaces::topics::{parse_spec, TopicSpec};
use aviary_interfaces::zero_copy::PlainOldDataWithoutPadding;
use aviary_recorder::decode_cdr;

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
    /// The file was not finished (its recorder was killed): read up to its torn end.
    pub partial: bool,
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

/// The MCAP magic that opens and closes a finished file.
pub const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Whether `bytes` end like a finished MCAP file (its footer and closing magic): a file
/// whose recorder was killed does not, and is read up to its torn end.
pub fn is_finished(bytes: &[u8]) -> bool {
    bytes.len() >= 2 * MCAP_MAGIC.len() && bytes.ends_with(MCAP_MAGIC)
}

/// A file that starts as MCAP and does not end as a finished one (its recorder was
/// killed); anything that does not start as MCAP is not MCAP at all.
pub fn is_torn(bytes: &[u8]) -> bool {
    bytes.starts_with(MCAP_MAGIC) && !is_finished(bytes)
}

/// Memory-maps the recording at `path` for reading: a regular file only (not a
/// directory, a pipe, or a device — `/dev/zero` would map endless zeros).
pub fn map_recording(path: &Path) -> std::io::Result<memmap2::Mmap> {
    let file = std::fs::File::open(path)?;
    if !file.metadata()?.is_file() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "is not a regular file",
        ));
    }
    // SAFETY: the map is read-only and private to this process. Recordings are written
    // once, by the recorder, before they are read; a file truncated by another process
    // while mapped would fault (SIGBUS), which is the usual contract of reading a file
    // by mmap.
    unsafe { memmap2::Mmap::map(&file) }
}

/// The warning a reader prints for a file that is not [`is_finished`].
pub fn partial_warning(path: &Path) -> String {
    format!(
        "warning: {} is incomplete (no MCAP footer: its recorder did not finish it); reading \
         it up to its torn end. `aviary recover {}` rewrites what is readable as a complete, \
         indexed file",
        path.display(),
        path.display()
    )
}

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
        let file = RecordingFile::open(path).map_err(|e| match e {
            RecordingOpenError::Read { source, .. } => read_err(source.to_string()),
            RecordingOpenError::Mcap { source, .. } => read_err(source.to_string()),
            RecordingOpenError::NoMetadata { .. } => RecordingError::NoMetadata { path: p.clone() },
        })?;
        let meta = file.meta.clone();
        let partial = file.is_partial();
        let scenario_text = meta.get("scenario_toml").cloned().unwrap_or_default();
        let scenario = Scenario::from_toml_str(&scenario_text, &format!("{p} (recorded scenario)"))
            .map_err(|source| RecordingError::Scenario {
                path: p.clone(),
                source,
            })?;

        let mut checked: BTreeMap<u16, Option<RelativeTopic>> = BTreeMap::new();
        let mut messages = Vec::new();
        let mut channels = BTreeMap::new();
        // The one message loop over a file: RecordingFile (resim reads it the same way).
        for m in file.messages().map_err(|e| read_err(e.to_string()))? {
            let m = m.map_err(|e| read_err(e.to_string()))?;
            let ch = &m.channel;
            if let std::collections::btree_map::Entry::Vacant(slot) = checked.entry(ch.id) {
                let topic = parse_relative(&ch.name).filter(|_| keep(&ch.name));
                if let Some(t) = &topic {
                    Self::check_channel(&p, ch, t, &scenario)?;
                }
                slot.insert(topic);
            }
            *channels.entry(ch.name.clone()).or_insert(0u64) += 1;
            if let Some(Some(topic)) = checked.get(&ch.id) {
                messages.push(RecordedMessage {
                    channel: ch.name.clone(),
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
            partial,
        })
    }

    fn check_channel(
        p: &str,
        ch: &RecordedChannel,
        t: &RelativeTopic,
        scenario: &Scenario,
    ) -> Result<(), RecordingError> {
        let recorded =
            ch.metadata
                .get(LAYOUT_HASH_KEY)
                .ok_or_else(|| RecordingError::NoLayout {
                    path: p.to_string(),
                    channel: ch.name.clone(),
                })?;
        let current = format!("{:016x}", expected_layout(t.kind));
        if *recorded != current {
            return Err(RecordingError::LayoutChanged {
                path: p.to_string(),
                channel: ch.name.clone(),
                type_name: ch
                    .metadata
                    .get(TYPE_NAME_KEY)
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
                    channel: ch.name.clone(),
                    vehicle: v,
                    vehicles: scenario.vehicles.len(),
                });
            }
        }
        Ok(())
    }
}

/// Causal rank of `kind` among the messages of one frame (its row in the topic table):
/// sort by `(log time, frame_order(kind), vehicle)` for the playing order of
/// [`Recording::load`].
pub fn frame_order(kind: TopicKind) -> usize {
    rank(kind)
}

/// Channel metadata key of the message type the recorder wrote.
pub const TYPE_NAME_KEY: &str = "aviary.type_name";
/// Channel metadata key of the layout hash (16 hex digits) the recorder wrote.
pub const LAYOUT_HASH_KEY: &str = "aviary.layout_hash";

/// [`RecordingFile::open`] failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingOpenError {
    #[error("cannot read recording {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("recording {path} is not a readable MCAP file: {source}")]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    #[error("recording {path} has no `{RUN_METADATA}` metadata (not an Aviary recording?)")]
    NoMetadata { path: PathBuf },
}

/// A recording mapped into memory with its [`RUN_METADATA`], before any scenario is
/// chosen: for tools that may run another scenario than the recorded one (`aviary
/// resim --scenario`) and check each channel themselves. Its messages stream in file
/// order from [`RecordingFile::messages`].
#[derive(Debug)]
pub struct RecordingFile {
    pub path: PathBuf,
    /// The [`RUN_METADATA`] record (run, seed, scenario_toml, …).
    pub meta: BTreeMap<String, String>,
    /// The file, memory-mapped: pages are read on demand and may be dropped again, so a
    /// recording larger than memory streams.
    bytes: memmap2::Mmap,
    /// No MCAP footer ([`RecordingFile::is_partial`]).
    partial: bool,
}

/// [`run_metadata`] of the records before the first unreadable one.
fn run_metadata_before_tear(bytes: &[u8]) -> Option<BTreeMap<String, String>> {
    for rec in mcap::read::LinearReader::new(bytes).ok()? {
        match rec {
            Ok(mcap::records::Record::Metadata(m)) if m.name == RUN_METADATA => {
                return Some(m.metadata)
            }
            Ok(_) => {}
            Err(_) => return None,
        }
    }
    None
}

impl RecordingFile {
    /// Maps `path` and finds its [`RUN_METADATA`] record.
    pub fn open(path: &Path) -> Result<RecordingFile, RecordingOpenError> {
        let read_err = |source| RecordingOpenError::Read {
            path: path.to_path_buf(),
            source,
        };
        let bytes = map_recording(path).map_err(read_err)?;
        let partial = is_torn(&bytes);
        let meta = match run_metadata(&bytes) {
            Ok(m) => m,
            // A torn file: the records before the tear count (the recorder writes the
            // run metadata first).
            Err(_) if partial => run_metadata_before_tear(&bytes),
            Err(source) => {
                return Err(RecordingOpenError::Mcap {
                    path: path.to_path_buf(),
                    source,
                })
            }
        }
        .ok_or_else(|| RecordingOpenError::NoMetadata {
            path: path.to_path_buf(),
        })?;
        Ok(RecordingFile {
            path: path.to_path_buf(),
            meta,
            bytes,
            partial,
        })
    }

    /// The file has no MCAP footer (its recorder was killed): its messages end at the
    /// last whole chunk, without an error ([`partial_warning`] says so).
    pub fn is_partial(&self) -> bool {
        self.partial
    }

    /// The whole file, as mapped.
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// Every message of the recording, in file order (the order the recorder wrote
    /// them), each with its channel; stops at the first MCAP error (an error of a
    /// finished file; a partial file just ends there).
    pub fn messages(&self) -> Result<RecordingMessages<'_>, mcap::McapError> {
        Ok(RecordingMessages {
            stream: mcap::MessageStream::new(&self.bytes)?,
            channels: BTreeMap::new(),
            partial: self.partial,
            ended: false,
        })
    }
}

/// One channel of a recording, as [`RecordingFile::messages`] meets it.
#[derive(Debug, Clone)]
pub struct RecordedChannel {
    /// MCAP channel id (unique within the file).
    pub id: u16,
    /// Recording channel (`/v0/state`).
    pub name: String,
    /// Its row of the topic table; `None`: not one of Aviary's topics.
    pub spec: Option<&'static TopicSpec>,
    /// The vehicle a per-vehicle channel is for.
    pub vehicle: Option<u32>,
    /// What the recorder wrote about it ([`TYPE_NAME_KEY`], [`LAYOUT_HASH_KEY`], …).
    pub metadata: BTreeMap<String, String>,
}

/// A channel does not carry what this build's topic table says its topic carries.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ChannelCheckError {
    #[error("channel `{channel}` has no `{key}` metadata")]
    NoMetadata { channel: String, key: &'static str },
    #[error("channel `{channel}` carries `{recorded}`, expected `{expected}`")]
    Type {
        channel: String,
        recorded: String,
        expected: &'static str,
    },
    #[error(
        "channel `{channel}`: `{type_name}` was recorded with layout hash {recorded}, this \
         build's `{type_name}` has {current}"
    )]
    Layout {
        channel: String,
        type_name: &'static str,
        recorded: String,
        current: String,
    },
}

impl RecordedChannel {
    fn of(ch: &mcap::Channel<'_>) -> RecordedChannel {
        let (spec, vehicle) = match parse_spec(&ch.topic) {
            Some((spec, vehicle, _)) => (Some(spec), vehicle),
            None => (None, None),
        };
        RecordedChannel {
            id: ch.id,
            name: ch.topic.clone(),
            spec,
            vehicle,
            metadata: ch.metadata.clone(),
        }
    }

    /// Checks the recorder's [`TYPE_NAME_KEY`] (then [`LAYOUT_HASH_KEY`]) against this
    /// build's row of the channel's topic: the same type, with the same layout. A slice
    /// topic (clouds) is checked by its layout hash alone, which covers its header and
    /// element types; a channel that is not an Aviary topic has nothing to check.
    pub fn check(&self) -> Result<(), ChannelCheckError> {
        let Some(spec) = self.spec else {
            return Ok(());
        };
        let meta = |key: &'static str| {
            self.metadata
                .get(key)
                .ok_or_else(|| ChannelCheckError::NoMetadata {
                    channel: self.name.clone(),
                    key,
                })
        };
        if spec.slice.is_none() {
            let recorded = meta(TYPE_NAME_KEY)?;
            if recorded != spec.type_name() {
                return Err(ChannelCheckError::Type {
                    channel: self.name.clone(),
                    recorded: recorded.clone(),
                    expected: spec.type_name(),
                });
            }
        }
        let recorded = meta(LAYOUT_HASH_KEY)?;
        let current = format!("{:016x}", spec.layout_hash());
        if *recorded != current {
            return Err(ChannelCheckError::Layout {
                channel: self.name.clone(),
                type_name: spec.type_name(),
                recorded: recorded.clone(),
                current,
            });
        }
        Ok(())
    }
}

/// The messages of a [`RecordingFile`], in file order.
pub struct RecordingMessages<'a> {
    stream: mcap::MessageStream<'a>,
    /// Channels met so far, by MCAP id.
    channels: BTreeMap<u16, Arc<RecordedChannel>>,
    /// A partial file ends at its first error.
    partial: bool,
    ended: bool,
}

impl<'a> Iterator for RecordingMessages<'a> {
    type Item = Result<ChannelMessage<'a>, mcap::McapError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.ended {
            return None;
        }
        let m = match self.stream.next()? {
            Ok(m) => m,
            Err(_) if self.partial => {
                self.ended = true;
                return None;
            }
            Err(e) => {
                self.ended = true;
                return Some(Err(e));
            }
        };
        let channel = self
            .channels
            .entry(m.channel.id)
            .or_insert_with(|| Arc::new(RecordedChannel::of(&m.channel)))
            .clone();
        Some(Ok(ChannelMessage {
            channel,
            log_time: m.log_time,
            data: m.data,
        }))
    }
}

/// One message of [`RecordingFile::messages`].
#[derive(Debug, Clone)]
pub struct ChannelMessage<'a> {
    /// Its channel (shared by every message of the channel).
    pub channel: Arc<RecordedChannel>,
    /// Sim time [ns].
    pub log_time: u64,
    /// CDR bytes (4-byte encapsulation header + payload).
    pub data: Cow<'a, [u8]>,
}

/// A recorded message does not decode as the type asked for.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("a message on `{channel}` does not decode as `{type_name}` ({len} bytes)")]
pub struct MessageDecodeError {
    pub channel: String,
    pub type_name: &'static str,
    /// Length of the CDR bytes [bytes].
    pub len: usize,
}

impl ChannelMessage<'_> {
    /// The message as a `T` (pick the type of a topic kind with
    /// `aviary_interfaces::with_message_type!`): a CDR header and at least
    /// `size_of::<T>()` bytes.
    pub fn decode<T: PlainOldDataWithoutPadding + Schema>(&self) -> Result<T, MessageDecodeError> {
        decode_cdr::<T>(&self.data).ok_or_else(|| MessageDecodeError {
            channel: self.channel.name.clone(),
            type_name: T::schema().type_name,
            len: self.data.len(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A channel of table row `spec` with the metadata the recorder writes for it.
    fn channel(spec: &'static TopicSpec, type_name: &str) -> RecordedChannel {
        RecordedChannel {
            id: 1,
            name: "/v0/x".to_string(),
            spec: Some(spec),
            vehicle: Some(0),
            metadata: BTreeMap::from([
                (TYPE_NAME_KEY.to_string(), type_name.to_string()),
                (
                    LAYOUT_HASH_KEY.to_string(),
                    format!("{:016x}", spec.layout_hash()),
                ),
            ]),
        }
    }

    #[test]
    fn a_channel_passes_with_its_rows_type_and_layout_only() {
        for spec in TABLE {
            if spec.slice.is_some() {
                // The recorder names a slice topic's type after its element and header;
                // its layout hash covers both.
                assert_eq!(
                    channel(spec, "[aviary::Point] + aviary::CloudHeader").check(),
                    Ok(())
                );
                continue;
            }
            let ok = channel(spec, spec.type_name());
            assert_eq!(ok.check(), Ok(()), "{}", spec.pattern);

            let other = channel(spec, "aviary::Other").check();
            assert!(
                matches!(&other, Err(ChannelCheckError::Type { recorded, expected, .. })
                    if recorded == "aviary::Other" && *expected == spec.type_name()),
                "{other:?}"
            );

            let mut moved = ok.clone();
            moved
                .metadata
                .insert(LAYOUT_HASH_KEY.to_string(), "0123456789abcdef".into());
            assert!(
                matches!(moved.check(), Err(ChannelCheckError::Layout { .. })),
                "{}",
                spec.pattern
            );

            for key in [TYPE_NAME_KEY, LAYOUT_HASH_KEY] {
                let mut bare = ok.clone();
                bare.metadata.remove(key);
                assert_eq!(
                    bare.check(),
                    Err(ChannelCheckError::NoMetadata {
                        channel: "/v0/x".to_string(),
                        key
                    })
                );
            }
        }
        let foreign = RecordedChannel {
            spec: None,
            vehicle: None,
            metadata: BTreeMap::new(),
            ..channel(&TABLE[0], "")
        };
        assert_eq!(
            foreign.check(),
            Ok(()),
            "not an Aviary topic: nothing to check"
        );
    }
}
