//! The MCAP file: one channel per topic, ros2msg schemas, metadata, periodic flushes.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};

/// A recorder file operation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecorderError {
    #[error("cannot create recording {path}: {source}")]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("MCAP write to {path}: {source}")]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error("unknown channel `{0}`")]
    UnknownChannel(String),
}

/// The `offered_qos_profiles` channel metadata of the MCAP `ros2` profile (rosbag2's
/// YAML): what an Aviary topic offers in ROS 2 terms — keep all (the recorder gets every
/// message, checked by sequence numbers), reliable, volatile (no history for late
/// subscribers), automatic liveliness, no deadline or lifespan (rosbag2's "infinite").
pub const OFFERED_QOS_PROFILES: &str = "- history: 2
  depth: 0
  reliability: 1
  durability: 2
  deadline:
    sec: 2147483647
    nsec: 4294967295
  lifespan:
    sec: 2147483647
    nsec: 4294967295
  liveliness: 1
  liveliness_lease_duration:
    sec: 2147483647
    nsec: 4294967295
  avoid_ros_namespace_conventions: false
";

/// zstd level of the chunks: 1, zstd's fastest standard level. The recorder is a
/// lockstep participant on a machine whose cores the whole group shares, and
/// compression is most of its CPU time (perf: zstd's block compressor is its top
/// symbol); level 1 costs about half of the default level 3 for a few percent more
/// bytes (BENCHMARKS.md §7.2).
pub const ZSTD_LEVEL: u32 = 1;

/// What a channel carries.
#[derive(Debug, Clone)]
pub struct ChannelSpec {
    /// Channel topic, e.g. `/v0/state`.
    pub topic: String,
    /// Schema name, e.g. `aviary_msgs/msg/State`.
    pub schema_name: String,
    /// ros2msg schema text.
    pub schema_text: String,
    /// iceoryx2 type name, e.g. `aviary::State`.
    pub type_name: String,
    /// Layout hash of the message type.
    pub layout_hash: u64,
}

/// A channel that is not an Aviary topic: any schema and message encoding.
#[derive(Debug, Clone, Copy)]
pub struct EncodedChannelSpec<'a> {
    pub topic: &'a str,
    pub schema_name: &'a str,
    /// MCAP schema encoding, e.g. `protobuf`.
    pub schema_encoding: &'a str,
    /// The schema (for `protobuf`: a binary `FileDescriptorSet`).
    pub schema_data: &'a [u8],
    /// MCAP message encoding, e.g. `protobuf`.
    pub message_encoding: &'a str,
}

/// An MCAP file being written (zstd chunks).
pub struct McapRecorder {
    writer: mcap::Writer<BufWriter<File>>,
    channels: BTreeMap<String, u16>,
    path: PathBuf,
    messages: u64,
    bytes: u64,
}

impl McapRecorder {
    /// Creates `path` (and its parent directory) with the `ros2` profile: every channel
    /// will be ros2msg/cdr.
    pub fn create(path: &Path) -> Result<Self, RecorderError> {
        Self::create_with_profile(path, "ros2")
    }

    /// Creates `path` with MCAP profile `profile` (`""` when the file also carries
    /// channels of other encodings, which the `ros2` profile does not allow).
    pub fn create_with_profile(path: &Path, profile: &str) -> Result<Self, RecorderError> {
        if let Some(parent) = path.parent() {
            if !parent.as_os_str().is_empty() {
                std::fs::create_dir_all(parent).map_err(|source| RecorderError::Create {
                    path: path.to_path_buf(),
                    source,
                })?;
            }
        }
        let file = File::create(path).map_err(|source| RecorderError::Create {
            path: path.to_path_buf(),
            source,
        })?;
        let writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_level(ZSTD_LEVEL)
            .chunk_size(Some(4 * 1024 * 1024))
            .profile(profile)
            .create(BufWriter::new(file))
            .map_err(|source| RecorderError::Mcap {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(McapRecorder {
            writer,
            channels: BTreeMap::new(),
            path: path.to_path_buf(),
            messages: 0,
            bytes: 0,
        })
    }

    fn err(&self, source: mcap::McapError) -> RecorderError {
        RecorderError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    /// Adds a channel (its schema is deduplicated by content).
    pub fn add_channel(&mut self, spec: &ChannelSpec) -> Result<u16, RecorderError> {
        let schema = self
            .writer
            .add_schema(&spec.schema_name, "ros2msg", spec.schema_text.as_bytes())
            .map_err(|e| self.err(e))?;
        let mut meta = BTreeMap::new();
        meta.insert("aviary.type_name".to_string(), spec.type_name.clone());
        meta.insert(
            "aviary.layout_hash".to_string(),
            format!("{:016x}", spec.layout_hash),
        );
        meta.insert(
            "offered_qos_profiles".to_string(),
            OFFERED_QOS_PROFILES.to_string(),
        );
        let id = self
            .writer
            .add_channel(schema, &spec.topic, "cdr", &meta)
            .map_err(|e| self.err(e))?;
        self.channels.insert(spec.topic.clone(), id);
        Ok(id)
    }

    /// Adds a channel with its own schema and message encodings (e.g. Foxglove's
    /// `protobuf` schemas) and no Aviary metadata: it is not one of Aviary's topics.
    pub fn add_encoded_channel(
        &mut self,
        spec: &EncodedChannelSpec<'_>,
    ) -> Result<u16, RecorderError> {
        let schema = self
            .writer
            .add_schema(spec.schema_name, spec.schema_encoding, spec.schema_data)
            .map_err(|e| self.err(e))?;
        let id = self
            .writer
            .add_channel(schema, spec.topic, spec.message_encoding, &BTreeMap::new())
            .map_err(|e| self.err(e))?;
        self.channels.insert(spec.topic.to_string(), id);
        Ok(id)
    }

    /// Writes one message (CDR bytes) on a known channel at sim time `log_time_ns`.
    pub fn write(
        &mut self,
        channel: u16,
        seq: u64,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<(), RecorderError> {
        let header = MessageHeader {
            channel_id: channel,
            sequence: seq as u32,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|e| self.err(e))?;
        self.messages += 1;
        self.bytes += data.len() as u64;
        Ok(())
    }

    /// Channel id of `topic`.
    pub fn channel(&self, topic: &str) -> Result<u16, RecorderError> {
        self.channels
            .get(topic)
            .copied()
            .ok_or_else(|| RecorderError::UnknownChannel(topic.to_string()))
    }

    /// A metadata record (`name` → key/value pairs).
    pub fn metadata(
        &mut self,
        name: &str,
        pairs: BTreeMap<String, String>,
    ) -> Result<(), RecorderError> {
        self.writer
            .write_metadata(&Metadata {
                name: name.to_string(),
                metadata: pairs,
            })
            .map_err(|e| self.err(e))
    }

    /// Closes the current chunk so a killed recorder leaves a file recoverable to here.
    pub fn flush(&mut self) -> Result<(), RecorderError> {
        self.writer.flush().map_err(|e| self.err(e))
    }

    /// Writes the summary and footer; the file is complete afterwards.
    pub fn finish(mut self) -> Result<(u64, u64), RecorderError> {
        self.writer.finish().map_err(|e| self.err(e))?;
        Ok((self.messages, self.bytes))
    }

    pub fn messages(&self) -> u64 {
        self.messages
    }

    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}
