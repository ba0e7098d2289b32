//! Attaching a custom process to a run: what the supervisor hands a `[[process]]`
//! (environment `AVIARY_RUN`, `AVIARY_SCENARIO`, `AVIARY_PROCESS`, `AVIARY_PROCESS_ID`,
//! `AVIARY_LOCKSTEP`), or — started by hand — a run name, from which the run's
//! effective scenario is read. The protocol is in `docs/attach.md`.

use std::time::Duration;

use iceoryx2::prelude::*;

use super::{waitset, Bus, BusError, Listener, Publisher, Subscriber, WaitOutcome, Waiter};
use crate::msgs::{Ack, Clock, Header, RUN_LEVEL};
use crate::scenario::{Scenario, ScenarioError};
use crate::topics::{RunName, RunNameError, Topics};

/// Attaching failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AttachError {
    #[error("no run given: set AVIARY_RUN (the supervisor does) or pass --run NAME")]
    NoRun,
    #[error(transparent)]
    RunName(#[from] RunNameError),
    #[error("bad {var}=`{value}`: {message}")]
    Env {
        var: &'static str,
        value: String,
        message: String,
    },
    #[error("run `{run}` is not live (no {path}); start it with `aviary run --realtime` or `aviary replay`")]
    NotLive { run: String, path: String },
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Bus(#[from] BusError),
}

/// A custom process's connection to a run.
pub struct Attached {
    pub run: RunName,
    /// Process name (node name, `proc/<name>/ack`).
    pub name: String,
    pub scenario: Scenario,
    pub topics: Topics,
    pub bus: Bus,
    /// Ready-event id from the supervisor (`None` when started by hand).
    pub id: Option<u64>,
    /// Declared a lockstep participant: acknowledges clock frames.
    pub lockstep: bool,
    ack: Option<Publisher<Ack>>,
    acks_sent: u64,
}

fn env(var: &'static str) -> Option<String> {
    std::env::var(var).ok().filter(|v| !v.is_empty())
}

impl Attached {
    /// Attaches from the supervisor's environment; `run` and `name` (command-line
    /// values) override it — by hand, `run` is required and the process is not a
    /// lockstep participant.
    pub fn from_env(run: Option<&str>, name: &str) -> Result<Self, AttachError> {
        let run = match run.map(str::to_string).or_else(|| env("AVIARY_RUN")) {
            Some(r) => RunName::new(&r)?,
            None => return Err(AttachError::NoRun),
        };
        let name = env("AVIARY_PROCESS").unwrap_or_else(|| name.to_string());
        let id = match env("AVIARY_PROCESS_ID") {
            Some(v) => Some(v.parse::<u64>().map_err(|e| AttachError::Env {
                var: "AVIARY_PROCESS_ID",
                value: v.clone(),
                message: e.to_string(),
            })?),
            None => None,
        };
        let lockstep = env("AVIARY_LOCKSTEP").as_deref() == Some("1");
        let scenario_path = env("AVIARY_SCENARIO")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|| run.scenario_path());
        if !scenario_path.is_file() {
            return Err(AttachError::NotLive {
                run: run.to_string(),
                path: scenario_path.display().to_string(),
            });
        }
        let scenario = Scenario::from_file(&scenario_path)?;
        let topics = Topics::new(&run, &scenario);
        let bus = Bus::open(&run, &name)?;
        let ack = if lockstep {
            Some(bus.publisher(&topics.process_ack(&name))?)
        } else {
            None
        };
        Ok(Attached {
            run,
            name,
            scenario,
            topics,
            bus,
            id,
            lockstep,
            ack,
            acks_sent: 0,
        })
    }

    /// Tells the supervisor every port exists (only when it started this process).
    pub fn notify_ready(&self) -> Result<(), BusError> {
        let Some(id) = self.id else {
            return Ok(());
        };
        let name = self.topics.ready_event();
        self.bus
            .notifier(&name)?
            .notify_with_custom_event_id(EventId::new(id as usize))
            .map_err(|e| BusError::port("notify", &name, format!("{e:?}")))?;
        Ok(())
    }

    /// Acknowledges clock frame `frame` (lockstep participants; no-op otherwise).
    pub fn ack(&mut self, frame: u64, stamp_ns: u64) -> Result<(), BusError> {
        if let Some(p) = &mut self.ack {
            self.acks_sent += 1;
            p.publish(Ack {
                header: Header::new(RUN_LEVEL, frame, stamp_ns, 0),
                messages: self.acks_sent,
                bytes: 0,
            })?;
        }
        Ok(())
    }

    /// The loop of an attached process: announces readiness, then blocks until the
    /// clock or one of `inputs` is notified, calls `on_wake` to drain and process, and
    /// acknowledges the latest clock frame (participants). Returns after the final
    /// clock, on SIGINT/SIGTERM, or when no clock came for `idle` (the run ended).
    pub fn serve<E: From<BusError>>(
        &mut self,
        clock: &Subscriber<Clock>,
        inputs: Vec<&Listener>,
        idle: Duration,
        mut on_wake: impl FnMut() -> Result<(), E>,
    ) -> Result<(), E> {
        let ws = waitset()?;
        let mut listeners = vec![clock.listener()];
        listeners.extend(inputs);
        let waiter = Waiter::new(&ws, listeners)?;
        self.notify_ready()?;
        loop {
            match waiter.wait(idle)? {
                WaitOutcome::Terminate => return Ok(()),
                WaitOutcome::TimedOut if !self.run.scenario_path().is_file() => return Ok(()),
                _ => {}
            }
            let mut latest: Option<Clock> = None;
            clock.drain(|c| latest = Some(c))?;
            on_wake()?;
            if let Some(c) = latest {
                self.ack(c.header.frame, c.header.stamp_ns)?;
                if c.is_final() {
                    return Ok(());
                }
            }
        }
    }
}
