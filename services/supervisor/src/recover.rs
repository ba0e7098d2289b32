//! `aviary recover FILE [--out OUT]`: rewrites what is readable of a recording whose
//! recorder did not finish it (killed, a crash, a full disk) as a complete, indexed
//! MCAP file, as `mcap recover` and `ros2 bag reindex` do.
//!
//! Read: the header's profile, every metadata record before the tear (the recorder
//! writes `aviary.run` first), and every message before the first unreadable record
//! (the torn last chunk: the recorder closes a chunk at least every second of wall and
//! of sim time, so that is all that is lost). Written: the metadata, the same schemas
//! and channels with their ids and metadata, the messages in file order with their
//! sequence and times, and a summary section with its indexes. A channel whose every
//! message was in the torn chunk is not in the output.

use std::collections::BTreeSet;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Record};
use mcap::{Compression, WriteOptions};

/// `aviary recover`.
#[derive(Debug, Clone, clap::Args)]
pub struct RecoverArgs {
    /// The recording to recover (it is only read).
    pub file: PathBuf,
    /// Where to write the recovered file (default: FILE with `.recovered.mcap`).
    #[arg(long, short = 'o', value_name = "PATH")]
    pub out: Option<PathBuf>,
}

/// What [`recover`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovered {
    pub out: PathBuf,
    pub messages: u64,
    pub channels: usize,
    pub metadata: usize,
    /// The input was already a finished file (recovering it copies it).
    pub input_was_finished: bool,
    /// Sim time of the last message kept [ns].
    pub last_log_time: Option<u64>,
}

/// Why nothing could be recovered.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecoverError {
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is not an MCAP file (no MCAP magic at its start)")]
    NotMcap { path: PathBuf },
    #[error("--out {out} is the input file: choose another path")]
    SameFile { out: PathBuf },
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error("cannot create {path}: {source}")]
    Create {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl RecoverError {
    /// Bad input (exit 2) rather than a failure to write (exit 1).
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            RecoverError::Read { .. }
                | RecoverError::NotMcap { .. }
                | RecoverError::SameFile { .. }
        )
    }
}

/// The default output path: `x.mcap` → `x.recovered.mcap`.
pub fn default_out(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map_or("recording".into(), |s| s.to_string_lossy());
    file.with_file_name(format!("{stem}.recovered.mcap"))
}

/// Recovers `args.file` (module doc).
pub fn recover(args: &RecoverArgs) -> Result<Recovered, RecoverError> {
    let path = &args.file;
    let read_err = |source| RecoverError::Read {
        path: path.clone(),
        source,
    };
    let bytes = crate::recording::map_recording(path).map_err(read_err)?;
    if !bytes.starts_with(crate::recording::MCAP_MAGIC) {
        return Err(RecoverError::NotMcap { path: path.clone() });
    }
    let out = args.out.clone().unwrap_or_else(|| default_out(path));
    if std::fs::canonicalize(&out).ok() == std::fs::canonicalize(path).ok() && out.exists() {
        return Err(RecoverError::SameFile { out });
    }

    // Header profile and metadata records up to the tear.
    let mut profile = String::new();
    let mut metadata = Vec::new();
    if let Ok(reader) = mcap::read::LinearReader::new(&bytes) {
        for rec in reader {
            match rec {
                Ok(Record::Header(h)) => profile = h.profile,
                Ok(Record::Metadata(m)) => metadata.push(m),
                Ok(_) => {}
                Err(_) => break,
            }
        }
    }

    let write_err = |source| RecoverError::Write {
        path: out.clone(),
        source,
    };
    let sink = std::fs::File::create(&out).map_err(|source| RecoverError::Create {
        path: out.clone(),
        source,
    })?;
    let mut w = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .compression_level(aviary_recorder::ZSTD_LEVEL)
        .profile(profile)
        .create(BufWriter::new(sink))
        .map_err(write_err)?;
    // Metadata first, as the recorder writes `aviary.run`.
    for m in &metadata {
        w.write_metadata(m).map_err(write_err)?;
    }
    let (mut schemas, mut channels) = (BTreeSet::new(), BTreeSet::new());
    let (mut messages, mut last_log_time) = (0u64, None);
    if let Ok(stream) = mcap::MessageStream::new(&bytes) {
        for m in stream {
            let Ok(m) = m else { break };
            let ch = &m.channel;
            if channels.insert(ch.id) {
                let schema_id = match &ch.schema {
                    Some(s) => {
                        if schemas.insert(s.id) {
                            w.add_schema_with_id(s.id, &s.name, &s.encoding, &s.data)
                                .map_err(write_err)?;
                        }
                        s.id
                    }
                    None => 0,
                };
                w.add_channel_with_id(
                    ch.id,
                    schema_id,
                    &ch.topic,
                    &ch.message_encoding,
                    &ch.metadata,
                )
                .map_err(write_err)?;
            }
            let header = MessageHeader {
                channel_id: ch.id,
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
            };
            w.write_to_known_channel(&header, &m.data)
                .map_err(write_err)?;
            messages += 1;
            last_log_time = Some(m.log_time);
        }
    }
    w.finish().map_err(write_err)?;
    Ok(Recovered {
        out,
        messages,
        channels: channels.len(),
        metadata: metadata.len(),
        input_was_finished: crate::recording::is_finished(&bytes),
        last_log_time,
    })
}
