//! Per-topic sequence tracking: a gap means a message was lost, which is a fault.

use std::collections::HashMap;

/// A lost or reordered message on a topic.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("gap on `{channel}`: expected seq {expected}, got {got} ({} message(s) lost)", got.saturating_sub(*expected))]
pub struct SequenceGap {
    pub channel: String,
    pub expected: u64,
    pub got: u64,
}

/// Checks that every channel's sequence numbers run 0, 1, 2, … without gaps.
#[derive(Debug, Default)]
pub struct SequenceTracker {
    next: HashMap<String, u64>,
}

impl SequenceTracker {
    /// Records `seq` on `channel`; an error if it is not the next expected one.
    pub fn observe(&mut self, channel: &str, seq: u64) -> Result<(), SequenceGap> {
        let next = self.next.entry(channel.to_string()).or_insert(0);
        if seq != *next {
            let gap = SequenceGap {
                channel: channel.to_string(),
                expected: *next,
                got: seq,
            };
            *next = seq + 1;
            return Err(gap);
        }
        *next += 1;
        Ok(())
    }

    /// Messages seen on `channel`.
    pub fn count(&self, channel: &str) -> u64 {
        self.next.get(channel).copied().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contiguous_passes_and_gap_is_reported() {
        let mut t = SequenceTracker::default();
        for s in 0..5 {
            t.observe("/v0/state", s).expect("contiguous");
        }
        t.observe("/clock", 0).expect("independent channels");
        let gap = t.observe("/v0/state", 7).expect_err("gap");
        assert_eq!((gap.expected, gap.got), (5, 7));
        assert!(gap.to_string().contains("2 message(s) lost"));
        assert_eq!(t.count("/v0/state"), 8);
    }
}
