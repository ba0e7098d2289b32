//! Where the sim's wall time goes, accumulated over the frame loop and published once
//! as [`RunStats`] at the end of the run: integrating, ray casting, publishing, waiting
//! for the other processes, and the round trip of every sync (control) frame.

use aviary_interfaces::msgs::{Header, RunStats, RUN_LEVEL};

/// Wall-time totals of the frame loop.
#[derive(Debug, Clone, Default)]
pub struct FrameTiming {
    /// Integrating the dynamics, all vehicles [ns].
    pub physics_ns: u128,
    /// Ray casting the depth images [ns].
    pub camera_ns: u128,
    /// Publishing what is due at a frame, ray casting included [ns].
    pub publish_ns: u128,
    /// Blocked waiting for other processes' outputs and acknowledgements [ns].
    pub wait_ns: u128,
    /// One per sync frame: from before its states went out to every command back [ns].
    pub sync_samples: Vec<u64>,
}

impl FrameTiming {
    /// Nothing measured yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The statistics of a run that ended at `frame` (sim time `stamp_ns` [ns]) after
    /// `wall_ns` [ns] of wall time. Totals are truncated to `u64`.
    pub fn run_stats(&self, frame: u64, stamp_ns: u64, wall_ns: u64) -> RunStats {
        let mut sorted = self.sync_samples.clone();
        sorted.sort_unstable();
        RunStats {
            header: Header::new(RUN_LEVEL, frame, stamp_ns, 0),
            frames: frame,
            wall_ns,
            sim_ns: stamp_ns,
            physics_ns: self.physics_ns as u64,
            camera_ns: self.camera_ns as u64,
            publish_ns: self.publish_ns as u64,
            wait_ns: self.wait_ns as u64,
            sync_frames: sorted.len() as u64,
            sync_p50_ns: percentile(&sorted, 0.5),
            sync_p99_ns: percentile(&sorted, 0.99),
        }
    }
}

/// The `p`-quantile (0 ≤ p ≤ 1) of ascending `sorted` samples: the sample at rank
/// `round((n − 1)·p)`; 0 when there are none.
pub fn percentile(sorted: &[u64], p: f64) -> u64 {
    let rank = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted.get(rank).copied().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_pick_order_statistics() {
        let sorted: Vec<u64> = (1..=101).collect();
        assert_eq!(percentile(&sorted, 0.0), 1, "p0 is the minimum");
        assert_eq!(percentile(&sorted, 0.5), 51, "p50 is the median");
        assert_eq!(percentile(&sorted, 1.0), 101, "p100 is the maximum");
        assert_eq!(percentile(&[], 0.5), 0, "no samples");
        assert_eq!(percentile(&[7], 0.99), 7, "one sample is every quantile");
    }

    #[test]
    fn stats_carry_the_totals_and_order_free_percentiles() {
        let mut t = FrameTiming::new();
        t.physics_ns = 11;
        t.camera_ns = 22;
        t.publish_ns = 33;
        t.wait_ns = 44;
        // Recorded out of order: the percentiles do not depend on it.
        t.sync_samples = vec![900, 100, 500, 300, 700];
        let s = t.run_stats(1_000, 1_000_000_000, 2_000_000_000);
        assert_eq!(
            (s.physics_ns, s.camera_ns, s.publish_ns, s.wait_ns),
            (11, 22, 33, 44)
        );
        assert_eq!(
            (s.frames, s.sim_ns, s.wall_ns),
            (1_000, 1_000_000_000, 2_000_000_000)
        );
        assert_eq!(s.header.frame, 1_000);
        assert_eq!(s.header.stamp_ns, 1_000_000_000);
        assert_eq!(s.sync_frames, 5);
        assert_eq!(s.sync_p50_ns, 500);
        assert_eq!(s.sync_p99_ns, 900);
        assert!(s.sync_p50_ns <= s.sync_p99_ns);
    }
}
