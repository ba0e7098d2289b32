//! The recorder's lag bound, as bookkeeping over the clock frames the sim published:
//! before integrating frame k the recorder (and every custom lockstep participant) must
//! have acknowledged the last clock published at or before `k − max_lag`, so the sim
//! never runs more than `max_lag` frames ahead of what is on disk.

use std::collections::VecDeque;

/// Clock frames published and not yet acknowledged by every participant, oldest first.
#[derive(Debug, Clone, Default)]
pub struct PublishedClocks {
    frames: VecDeque<u64>,
}

impl PublishedClocks {
    /// Nothing published yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The clock of `frame` went out (frames are pushed in increasing order).
    pub fn push(&mut self, frame: u64) {
        self.frames.push_back(frame);
    }

    /// Forgets every clock frame `acked` covers: `acked` is the oldest frame every
    /// participant acknowledged ([`Progress::slowest_ack`]); `None` (someone has
    /// acknowledged nothing yet) keeps them all.
    ///
    /// [`Progress::slowest_ack`]: crate::lockstep::Progress::slowest_ack
    pub fn release(&mut self, acked: Option<u64>) {
        let Some(acked) = acked else {
            return;
        };
        while self.frames.front().is_some_and(|f| *f <= acked) {
            self.frames.pop_front();
        }
    }

    /// The clock frame that must be acknowledged before frame `k` is integrated: the
    /// last one still held that was published at or before `k − max_lag` (`None` while
    /// `k < max_lag` or when nothing that old is held).
    pub fn recorder_need(&self, k: u64, max_lag: u64) -> Option<u64> {
        let limit = k.checked_sub(max_lag)?;
        self.frames
            .iter()
            .take_while(|f| **f <= limit)
            .last()
            .copied()
    }

    /// The newest clock frame still held: at the end of the run everyone must have
    /// acknowledged it before the final clock goes out.
    pub fn newest(&self) -> Option<u64> {
        self.frames.back().copied()
    }

    /// Number of clock frames held.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Nothing held.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Clocks published every `period` frames up to `last`.
    fn published(period: u64, last: u64) -> PublishedClocks {
        let mut c = PublishedClocks::new();
        for f in (0..=last).step_by(period as usize) {
            c.push(f);
        }
        c
    }

    #[test]
    fn nothing_is_needed_within_the_first_max_lag_frames() {
        let c = published(10, 90);
        for k in 0..100 {
            assert_eq!(c.recorder_need(k, 100), None, "frame {k}");
        }
        assert_eq!(c.recorder_need(100, 100), Some(0));
    }

    #[test]
    fn the_need_is_the_newest_clock_at_least_max_lag_old() {
        let c = published(10, 300);
        for k in 100..=300 {
            let need = c
                .recorder_need(k, 100)
                .expect("a clock that old was published");
            // At or before k − max_lag, and no published clock in between.
            assert!(need <= k - 100);
            assert!(need + 10 > k - 100, "frame {k}: {need} is not the newest");
        }
    }

    #[test]
    fn acknowledged_clocks_are_not_needed_again() {
        let mut c = published(10, 300);
        c.release(None);
        assert_eq!(c.len(), 31, "no acknowledgement releases nothing");
        c.release(Some(150));
        assert_eq!(c.len(), 15);
        // Frame 240 would need clock 140, which is acknowledged.
        assert_eq!(c.recorder_need(240, 100), None);
        // Frame 260 needs clock 160, which is not.
        assert_eq!(c.recorder_need(260, 100), Some(160));
        c.release(Some(300));
        assert!(c.is_empty());
        assert_eq!(c.newest(), None);
    }

    #[test]
    fn the_final_need_is_the_newest_clock_held() {
        let mut c = published(10, 300);
        c.release(Some(200));
        assert_eq!(c.newest(), Some(300));
    }
}
