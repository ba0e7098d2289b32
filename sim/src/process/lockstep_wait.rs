//! Blocking on the lockstep inputs: until what is due has arrived (a participant later
//! than the deadline is a [`Fault`], announced by a fault event naming it), or until a
//! wall-clock instant (real-time pacing).
//!
//! While it blocks, the sim notifies the run's heartbeat event at least every
//! [`HEARTBEAT_PERIOD`], so the supervisor can tell a waiting sim from a hung or
//! stopped one. Time the sim itself spent stopped (SIGSTOP, Ctrl-Z: a wait that
//! returns more than [`STALL`] after it was due) does not count against a late
//! participant: after `fg` of a whole stopped group, the others get their full timeout.

use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use aviary_interfaces::bus::{Notifier, Publisher, WaitOutcome, Waiter};
use aviary_interfaces::msgs::{event_kind, Event, RUN_LEVEL};
use aviary_interfaces::topics::HEARTBEAT_PERIOD;
use aviary_sim::frame_events::sim_event;
use aviary_sim::lockstep::{Missing, Progress};

use super::ports::Inputs;

/// A lockstep fault (late participant, dead recorder, …): the process exits with
/// `EXIT_FAULT`.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Fault(pub String);

/// A wait that returns this much later than it was due means the sim was not
/// running (stopped, or starved of CPU): that time is not the other side's lateness.
pub const STALL: Duration = Duration::from_millis(500);

/// The sim's view of the other participants: what has arrived (the commands not yet
/// applied are kept by the input ports).
pub struct Lockstep<'a> {
    /// Blocks on every input's listener.
    pub waiter: Waiter<'a>,
    pub inputs: &'a Inputs,
    pub progress: Progress,
    /// How late a participant may be (the scenario's `lockstep.timeout_s`).
    pub timeout: Duration,
    /// The run's heartbeat event (module doc).
    pub heartbeat: Notifier,
    /// When the last heartbeat went out.
    pub last_beat: Instant,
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
        let mut deadline = t0 + limit;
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
            let step = left.min(HEARTBEAT_PERIOD);
            let asked = Instant::now();
            let outcome = self.waiter.wait(step)?;
            // Stopped meanwhile (module doc): move the deadline by the stall.
            let overslept = asked.elapsed().saturating_sub(step);
            if overslept > STALL {
                deadline += overslept;
            }
            self.beat()?;
            if outcome == WaitOutcome::Terminate {
                bail!("terminated at frame {frame}");
            }
        }
    }

    /// Real-time pacing: blocks until wall time `due` (inputs arriving meanwhile stay
    /// pending for the next drain).
    pub fn sleep_until(&mut self, due: Instant, frame: u64) -> Result<()> {
        loop {
            let left = due.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(());
            }
            let outcome = self.waiter.wait(left.min(HEARTBEAT_PERIOD))?;
            self.beat()?;
            if outcome == WaitOutcome::Terminate {
                bail!("terminated at frame {frame}");
            }
        }
    }

    /// Notifies the heartbeat if the last one is [`HEARTBEAT_PERIOD`] old.
    pub fn beat(&mut self) -> Result<()> {
        if self.last_beat.elapsed() >= HEARTBEAT_PERIOD {
            self.heartbeat
                .notify()
                .map_err(|e| anyhow::anyhow!("notifying the heartbeat: {e:?}"))?;
            self.last_beat = Instant::now();
        }
        Ok(())
    }
}
