//! Blocking on the lockstep inputs: until what is due has arrived (a participant later
//! than the deadline is a [`Fault`], announced by a fault event naming it), or until a
//! wall-clock instant (real-time pacing).

use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use aviary_interfaces::bus::{Publisher, WaitOutcome, Waiter};
use aviary_interfaces::msgs::{event_kind, Event, RUN_LEVEL};
use aviary_sim::frame_events::sim_event;
use aviary_sim::lockstep::{Missing, Progress};

use super::ports::Inputs;

/// A lockstep fault (late participant, dead recorder, …): the process exits with
/// `EXIT_FAULT`.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Fault(pub String);

/// The sim's view of the other participants: what has arrived (the commands not yet
/// applied are kept by the input ports).
pub struct Lockstep<'a> {
    /// Blocks on every input's listener.
    pub waiter: Waiter<'a>,
    pub inputs: &'a Inputs,
    pub progress: Progress,
    /// How late a participant may be (the scenario's `lockstep.timeout_s`).
    pub timeout: Duration,
}

impl Lockstep<'_> {
    /// Drains the inputs until `missing` reports nothing missing. On a wait longer
    /// than `limit` publishes a fault event (stamped `frame`, `stamp_ns`) on
    /// `run_events` naming the late participant and fails with a [`Fault`]. Returns
    /// the wall time spent [ns].
    pub fn wait_for(
        &mut self,
        limit: Duration,
        frame: u64,
        stamp_ns: u64,
        run_events: &mut Publisher<Event>,
        missing: impl Fn(&Progress) -> Option<Missing>,
    ) -> Result<u128> {
        let t0 = Instant::now();
        let deadline = t0 + limit;
        loop {
            self.inputs.drain(&mut self.progress)?;
            let Some(missing) = missing(&self.progress) else {
                return Ok(t0.elapsed().as_nanos());
            };
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                let text = format!(
                    "{} is late: no {} after {:.1} s",
                    missing.role,
                    missing,
                    limit.as_secs_f64()
                );
                let _ = run_events.publish(sim_event(
                    RUN_LEVEL,
                    frame,
                    stamp_ns,
                    event_kind::FAULT,
                    frame as f64,
                    missing.role.name(),
                    &text,
                ));
                return Err(Fault(text).into());
            }
            match self.waiter.wait(left)? {
                WaitOutcome::Terminate => bail!("terminated at frame {frame}"),
                WaitOutcome::Notified | WaitOutcome::TimedOut => {}
            }
        }
    }

    /// Real-time pacing: blocks until wall time `due` (inputs arriving meanwhile stay
    /// pending for the next drain).
    pub fn sleep_until(&self, due: Instant, frame: u64) -> Result<()> {
        loop {
            let left = due.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(());
            }
            if self.waiter.wait(left)? == WaitOutcome::Terminate {
                bail!("terminated at frame {frame}");
            }
        }
    }
}
