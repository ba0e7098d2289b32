//! Counting what the view skipped. The view drains its subscriptions at its own pace;
//! a subscriber's buffer keeps only the newest messages (iceoryx2 safe overflow), so
//! when the lockstep runs faster than the view forwards, the oldest are overwritten
//! and never reach it. The sequence numbers of each publisher run 0, 1, 2, …; a jump
//! is the number of messages the view never saw.

use std::collections::HashMap;

/// Messages seen and skipped, per (channel, publisher).
#[derive(Debug, Default)]
pub struct DropCounter {
    next: HashMap<(usize, u128), u64>,
    seen: u64,
    dropped: u64,
}

impl DropCounter {
    /// Records `seq` from `publisher` on channel `channel`. The first message of a
    /// publisher sets its baseline (a replay may start anywhere in a recording); a
    /// sequence number that goes back (a replay looping) starts a new baseline.
    pub fn observe(&mut self, channel: usize, publisher: u128, seq: u64) {
        self.seen += 1;
        match self.next.get_mut(&(channel, publisher)) {
            None => {
                self.next
                    .insert((channel, publisher), seq.saturating_add(1));
            }
            Some(next) => {
                if seq > *next {
                    self.dropped += seq - *next;
                }
                *next = seq.saturating_add(1);
            }
        }
    }

    /// Messages received.
    pub fn seen(&self) -> u64 {
        self.seen
    }

    /// Messages that were published but overwritten before the view read them.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_count_the_missing_messages_per_publisher() {
        let mut d = DropCounter::default();
        for s in [10, 11, 12] {
            d.observe(0, 1, s);
        }
        assert_eq!(d.dropped(), 0, "a late start is not a drop");
        d.observe(0, 1, 20);
        assert_eq!(d.dropped(), 7);
        d.observe(0, 2, 0);
        d.observe(1, 1, 5);
        assert_eq!(d.dropped(), 7, "other publishers and channels count apart");
        d.observe(0, 1, 3);
        d.observe(0, 1, 4);
        assert_eq!(d.dropped(), 7, "a loop restarts the baseline");
        assert_eq!(d.seen(), 8);
    }
}
