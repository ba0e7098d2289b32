//! Blocking on several listeners at once (iceoryx2 WaitSet), with a timeout and the
//! termination request iceoryx2 turns SIGINT/SIGTERM into.
//!
//! Only SIGINT and SIGTERM end a wait as [`WaitOutcome::Terminate`]. Any other signal
//! that interrupts the underlying `epoll_wait` (EINTR: `SIGCONT` after a stop — Ctrl-Z
//! then `fg`, `kill -STOP`/`-CONT` —, a tracer or debugger attaching, a signal with a
//! handler) makes iceoryx2 return `WaitSetRunResult::Interrupt`; the wait then resumes
//! for what is left of its timeout. A SIGINT/SIGTERM that caused the interruption is
//! seen by the resumed wait, which checks iceoryx2's termination flag first.

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use iceoryx2::waitset::{WaitSetGuard, WaitSetRunResult};

use super::{BusError, Ipc, Listener};

/// What a wait ended with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaitOutcome {
    /// At least one listener was notified (its notifications are consumed): drain the
    /// subscribers.
    Notified,
    /// The timeout passed without a notification.
    TimedOut,
    /// SIGINT/SIGTERM: finish and exit.
    Terminate,
}

/// A WaitSet over a fixed set of listeners. Create the listeners and the `WaitSet`
/// first, then the `Waiter` borrowing both.
pub struct Waiter<'a> {
    waitset: &'a WaitSet<Ipc>,
    listeners: Vec<&'a Listener>,
    _guards: Vec<WaitSetGuard<'a, 'a, Ipc>>,
}

/// A new WaitSet for a [`Waiter`].
pub fn waitset() -> Result<WaitSet<Ipc>, BusError> {
    WaitSetBuilder::new()
        .create::<Ipc>()
        .map_err(|e| BusError::port("create waitset", "", format!("{e:?}")))
}

impl<'a> Waiter<'a> {
    pub fn new(waitset: &'a WaitSet<Ipc>, listeners: Vec<&'a Listener>) -> Result<Self, BusError> {
        let mut guards = Vec::with_capacity(listeners.len());
        for l in &listeners {
            guards.push(
                waitset
                    .attach_notification(*l)
                    .map_err(|e| BusError::port("attach listener", "", format!("{e:?}")))?,
            );
        }
        Ok(Waiter {
            waitset,
            listeners,
            _guards: guards,
        })
    }

    /// Blocks until a listener is notified, `timeout` passes, or termination is
    /// requested. Pending notifications of every listener are consumed, so the next
    /// wait blocks again until something new arrives.
    pub fn wait(&self, timeout: Duration) -> Result<WaitOutcome, BusError> {
        self.wait_with(timeout, |_, _| {})
    }

    /// Like [`wait`](Self::wait), and calls `on_event(listener_index, event_id)` for
    /// every consumed notification (e.g. which role announced readiness).
    pub fn wait_with(
        &self,
        timeout: Duration,
        mut on_event: impl FnMut(usize, usize),
    ) -> Result<WaitOutcome, BusError> {
        let mut notified = false;
        let deadline = Instant::now().checked_add(timeout);
        let result = loop {
            let left = deadline.map_or(timeout, |d| d.saturating_duration_since(Instant::now()));
            let result = self
                .waitset
                .wait_and_process_once_with_timeout(
                    |_id| {
                        notified = true;
                        CallbackProgression::Continue
                    },
                    left,
                )
                .map_err(|e| BusError::port("wait", "", format!("{e:?}")))?;
            // EINTR (module doc): resume; a termination request is reported by the
            // next call, which checks for it before it blocks.
            if result != WaitSetRunResult::Interrupt || notified {
                break result;
            }
        };
        for (i, l) in self.listeners.iter().enumerate() {
            l.try_wait(|a| on_event(i, a.id.as_value()))
                .map_err(|e| BusError::port("consume notification", "", format!("{e:?}")))?;
        }
        Ok(match result {
            WaitSetRunResult::TerminationRequest => WaitOutcome::Terminate,
            _ if notified => WaitOutcome::Notified,
            _ => WaitOutcome::TimedOut,
        })
    }
}
