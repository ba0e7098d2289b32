//! Reading a run's MCAP back: every message with its channel's topic and encodings,
//! decoded with the recorder's own CDR passthrough (`decode_cdr`).

use std::collections::BTreeMap;
use std::path::Path;

use aviary_interfaces::msgs::{CloudHeader, Point, RunStats};
use aviary_interfaces::zero_copy::PlainOldDataWithoutPadding;
use aviary_recorder::decode_cdr;

/// One recorded message.
#[derive(Debug, Clone)]
pub struct Recorded {
    pub topic: String,
    /// `None` if the channel has no schema.
    pub schema_encoding: Option<String>,
    pub message_encoding: String,
    pub data: Vec<u8>,
}

/// A whole recording, in file order.
pub struct Recording {
    pub messages: Vec<Recorded>,
}

impl Recording {
    pub fn read(path: &Path) -> Recording {
        let bytes = std::fs::read(path)
            .unwrap_or_else(|e| panic!("reading recording {}: {e}", path.display()));
        let stream = mcap::MessageStream::new(&bytes)
            .unwrap_or_else(|e| panic!("{} is not an MCAP file: {e}", path.display()));
        let mut messages = Vec::new();
        for m in stream {
            let m = m.unwrap_or_else(|e| panic!("{}: bad MCAP record: {e}", path.display()));
            messages.push(Recorded {
                topic: m.channel.topic.clone(),
                schema_encoding: m.channel.schema.as_ref().map(|s| s.encoding.clone()),
                message_encoding: m.channel.message_encoding.clone(),
                data: m.data.into_owned(),
            });
        }
        Recording { messages }
    }

    /// Messages per topic.
    pub fn counts(&self) -> BTreeMap<String, usize> {
        let mut out = BTreeMap::new();
        for m in &self.messages {
            *out.entry(m.topic.clone()).or_insert(0) += 1;
        }
        out
    }

    pub fn count(&self, topic: &str) -> usize {
        self.messages.iter().filter(|m| m.topic == topic).count()
    }

    /// Payloads per channel, in recorded order, without the wall-clock timing
    /// channels (what two runs of one seed, or two groupings, must share byte for
    /// byte).
    pub fn payloads(&self) -> BTreeMap<String, Vec<Vec<u8>>> {
        let mut out: BTreeMap<String, Vec<Vec<u8>>> = BTreeMap::new();
        for m in &self.messages {
            // Timing diagnostics (the sim's `/stats`, each consensus process's
            // `swarm/consensus_stats`) are wall-clock measurements: not part of what
            // a run must reproduce.
            if m.topic != "/stats" && m.topic != "/swarm/consensus_stats" {
                out.entry(m.topic.clone()).or_default().push(m.data.clone());
            }
        }
        out
    }

    /// Every message of a swarm slice topic (`/swarm/state`, …): header and elements.
    pub fn swarm<E: PlainOldDataWithoutPadding>(
        &self,
        topic: &str,
    ) -> Vec<(aviary_interfaces::msgs::SwarmHeader, Vec<E>)> {
        self.messages
            .iter()
            .filter(|m| m.topic == topic)
            .map(|m| {
                let (h, raw, n) = aviary_recorder::decode_slice_cdr::<
                    E,
                    aviary_interfaces::msgs::SwarmHeader,
                >(&m.data)
                .unwrap_or_else(|| panic!("a message on {topic} does not decode"));
                let e: Vec<E> = raw
                    .chunks_exact(std::mem::size_of::<E>())
                    .map(|c| {
                        aviary_interfaces::zero_copy::from_bytes::<E>(c)
                            .unwrap_or_else(|| panic!("an element on {topic} does not decode"))
                    })
                    .collect();
                assert_eq!(e.len(), n, "{topic}: element count");
                (h, e)
            })
            .collect()
    }

    pub fn decode<T: PlainOldDataWithoutPadding>(&self, topic: &str) -> Vec<T> {
        self.messages
            .iter()
            .filter(|m| m.topic == topic)
            .enumerate()
            .map(|(i, m)| {
                decode_cdr::<T>(&m.data).unwrap_or_else(|| {
                    panic!(
                        "{topic} message #{i} ({} bytes) does not decode as {}",
                        m.data.len(),
                        std::any::type_name::<T>()
                    )
                })
            })
            .collect()
    }

    /// Cloud headers and point counts of `topic`; the byte length of each message must
    /// be exactly CDR header + `CloudHeader` + u32 count + count × `Point`.
    pub fn clouds(&self, topic: &str) -> Vec<(CloudHeader, u32)> {
        let head = 4 + size_of::<CloudHeader>();
        self.messages
            .iter()
            .filter(|m| m.topic == topic)
            .enumerate()
            .map(|(i, m)| {
                assert!(
                    m.data.len() >= head + 4,
                    "{topic} message #{i}: {} bytes, shorter than a cloud header",
                    m.data.len()
                );
                let h = decode_cdr::<CloudHeader>(&m.data[..head])
                    .unwrap_or_else(|| panic!("{topic} message #{i}: bad CDR header"));
                let n = u32::from_le_bytes(m.data[head..head + 4].try_into().expect("4 bytes"));
                assert_eq!(
                    m.data.len(),
                    head + 4 + n as usize * size_of::<Point>(),
                    "{topic} message #{i}: length disagrees with its point count {n}"
                );
                (h, n)
            })
            .collect()
    }

    /// The single end-of-run statistics message on `/stats`.
    pub fn stats(&self) -> RunStats {
        let stats = self.decode::<RunStats>("/stats");
        assert_eq!(
            stats.len(),
            1,
            "expected exactly one /stats message, found {}",
            stats.len()
        );
        stats[0]
    }
}
