//! aviary-recorder: the MCAP side of recording, with no IPC in it.
//!
//! Each topic becomes one MCAP channel with a `ros2msg` schema generated from the
//! message's schema description and `cdr` message encoding whose bytes are the 4-byte
//! CDR header followed by the raw, padding-free struct (for clouds: the header struct, a
//! `u32` count and the points) — lossless, one copy, readable by Foxglove and the
//! official `mcap` Python decoders. Sim time is the log time.
//!
//! Beside them (unless `--no-foxglove`), the recorder process writes Foxglove-native
//! channels converted from the same messages by `aviary-foxglove` (protobuf, Foxglove's
//! well-known schemas) through [`McapRecorder::add_encoded_channel`].

pub mod encoding;
pub mod sequence;
pub mod writer;

pub use encoding::{
    cloud_schema_text, decode_cdr, decode_slice_cdr, encode_cdr, encode_cloud_cdr,
    encode_slice_cdr, slice_padding, slice_schema_text, CDR_HEADER,
};
pub use sequence::{SequenceGap, SequenceTracker};
pub use writer::{ChannelSpec, EncodedChannelSpec, McapRecorder, RecorderError, ZSTD_LEVEL};
