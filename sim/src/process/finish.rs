//! The final frame: every participant answers everything published, the statistics
//! and the final clock go out, and the recorder (a complete file) and the custom
//! participants acknowledge it.

use anyhow::Result;
use aviary_interfaces::msgs::{Clock, Header, CLOCK_FINAL, RUN_LEVEL};

use super::frame_loop::FrameLoop;

/// The final acknowledgements may take this many lockstep timeouts (the recorder
/// closes its file first).
const FINAL_ACK_TIMEOUTS: u32 = 3;

impl FrameLoop<'_> {
    /// Ends the run at `frame` (sim time `stamp` [ns]).
    pub fn finish(mut self, frame: u64, stamp: u64) -> Result<()> {
        // Everyone must answer everything published, then the final clock.
        let need_rec = self.clocks.newest();
        let schedule = &self.sim.schedule;
        self.timing.wait_ns += self.lockstep.wait_for(
            self.lockstep.timeout,
            frame,
            stamp,
            &mut self.out.run_events,
            |p| p.missing(schedule, frame, need_rec, true),
        )?;
        let wall = self.wall0.elapsed();
        let stats = self.timing.run_stats(frame, stamp, wall.as_nanos() as u64);
        self.out.stats.publish(stats)?;
        self.out.clock.publish(Clock {
            header: Header::new(RUN_LEVEL, frame, stamp, 0),
            dt_ns: schedule.dt_ns,
            final_frame: frame,
            flags: CLOCK_FINAL,
            pad: 0,
        })?;
        // The recorder acknowledges a complete file with frame u64::MAX, the custom
        // participants the final frame.
        self.timing.wait_ns += self.lockstep.wait_for(
            self.lockstep.timeout * FINAL_ACK_TIMEOUTS,
            frame,
            stamp,
            &mut self.out.run_events,
            |p| p.final_ack_missing(frame),
        )?;
        eprintln!(
            "aviary-sim: {} frames ({:.2} s simulated) in {:.2} s wall",
            frame,
            stamp as f64 * 1e-9,
            wall.as_secs_f64()
        );
        Ok(())
    }
}
