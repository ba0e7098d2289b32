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

/// Checks that the sequence numbers of every (channel, publisher) run 0, 1, 2, …
/// without gaps.
#[derive(Debug, Default)]
pub struct SequenceTracker {
    next: HashMap<(u16, u128), u64>,
}

impl SequenceTracker {
    /// Records `seq` from `publisher` on channel `id` (named `channel`); an error if it
    /// is not the next expected one.
    pub fn observe(
        &mut self,
        id: u16,
        channel: &str,
        publisher: u128,
        seq: u64,
    ) -> Result<(), SequenceGap> {
        let next = self.next.entry((id, publisher)).or_insert(0);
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

    /// Messages seen on channel `id` from all its publishers.
    pub fn count(&self, id: u16) -> u64 {
        self.next
            .iter()
            .filter(|((c, _), _)| *c == id)
            .map(|(_, n)| n)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contiguous_passes_and_gap_is_reported() {
        let mut t = SequenceTracker::default();
        for s in 0..5 {
            t.observe(1, "/v0/state", 7, s).expect("contiguous");
        }
        t.observe(2, "/clock", 7, 0).expect("independent channels");
        t.observe(3, "/v0/events", 8, 0).expect("first publisher");
        t.observe(3, "/v0/events", 9, 0)
            .expect("second publisher counts on its own");
        let gap = t.observe(1, "/v0/state", 7, 7).expect_err("gap");
        assert_eq!((gap.expected, gap.got), (5, 7));
        assert!(gap.to_string().contains("2 message(s) lost"));
        assert_eq!(t.count(1), 8);
        assert_eq!(t.count(3), 2);
    }
}
