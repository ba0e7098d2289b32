//! What every role process does the same way: read its arguments, open the bus,
//! announce readiness.

use std::path::PathBuf;
use std::time::Duration;

use iceoryx2::prelude::*;

use super::{waitset, Bus, BusError, Listener, Publisher, Subscriber, WaitOutcome, Waiter};
use crate::msgs::Clock;
use crate::roles::Role;
use crate::scenario::Scenario;
use crate::topics::{RunName, Topic, Topics};

/// Arguments the supervisor passes to every role process:
/// `--run NAME --scenario PATH [--output PATH] [--no-foxglove]`.
#[derive(Debug, Clone)]
pub struct ProcessArgs {
    pub run: RunName,
    pub scenario_path: PathBuf,
    /// `--output PATH` (the recorder's file).
    pub output: Option<PathBuf>,
    /// `--no-foxglove`: the recorder writes only the raw Aviary channels.
    pub no_foxglove: bool,
    /// `--group G`: which process of a group role (consensus) this is.
    pub group: Option<usize>,
}

/// Bad command line of a role process.
#[derive(Debug, Clone, thiserror::Error)]
#[error(
    "{0}\nusage: <role> --run NAME --scenario PATH [--output PATH] [--no-foxglove] [--group G]"
)]
pub struct ArgsError(String);

impl ProcessArgs {
    /// Parses `std::env::args()`.
    pub fn from_env() -> Result<Self, ArgsError> {
        Self::parse(std::env::args().skip(1))
    }

    pub fn parse(args: impl IntoIterator<Item = String>) -> Result<Self, ArgsError> {
        let mut run = None;
        let mut scenario = None;
        let mut output = None;
        let mut no_foxglove = false;
        let mut group = None;
        let mut it = args.into_iter();
        while let Some(a) = it.next() {
            let mut value = || {
                it.next()
                    .ok_or_else(|| ArgsError(format!("{a} needs a value")))
            };
            match a.as_str() {
                "--run" => {
                    run = Some(RunName::new(&value()?).map_err(|e| ArgsError(e.to_string()))?)
                }
                "--scenario" => scenario = Some(PathBuf::from(value()?)),
                "--output" => output = Some(PathBuf::from(value()?)),
                "--no-foxglove" => no_foxglove = true,
                "--group" => {
                    let v = value()?;
                    let g: usize = v
                        .parse()
                        .map_err(|_| ArgsError(format!("--group `{v}` is not a process index")))?;
                    if g >= crate::scenario::MAX_CONSENSUS_PROCESSES {
                        return Err(ArgsError(format!(
                            "--group {g} is not below {}",
                            crate::scenario::MAX_CONSENSUS_PROCESSES
                        )));
                    }
                    group = Some(g);
                }
                other => return Err(ArgsError(format!("unknown argument `{other}`"))),
            }
        }
        Ok(ProcessArgs {
            run: run.ok_or_else(|| ArgsError("missing --run".into()))?,
            scenario_path: scenario.ok_or_else(|| ArgsError("missing --scenario".into()))?,
            output,
            no_foxglove,
            group,
        })
    }
}

/// A role process's context: scenario, topics, bus.
pub struct ProcessContext {
    pub args: ProcessArgs,
    pub scenario: Scenario,
    pub topics: Topics,
    pub bus: Bus,
    pub role: Role,
}

/// Startup failure of a role process.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StartError {
    #[error(transparent)]
    Args(#[from] ArgsError),
    #[error(transparent)]
    Scenario(#[from] crate::scenario::ScenarioError),
    #[error(transparent)]
    Bus(#[from] BusError),
}

impl ProcessContext {
    /// Reads the arguments and the scenario, opens the bus as `role`.
    pub fn start(role: Role) -> Result<Self, StartError> {
        let args = ProcessArgs::from_env()?;
        let scenario = Scenario::from_file(&args.scenario_path)?;
        let topics = Topics::new(&args.run, &scenario);
        let bus = Bus::open(&args.run, role.name())?;
        Ok(ProcessContext {
            args,
            scenario,
            topics,
            bus,
            role,
        })
    }

    /// The publisher of one of this role's outputs, or `None` when the scenario hands
    /// `topic` over to a custom process (`publish = ["v0/command"]`): then that process
    /// publishes it and this role must not.
    pub fn owned_publisher<T>(&self, topic: &Topic<T>) -> Result<Option<Publisher<T>>, BusError>
    where
        T: crate::msgs::Stamped + std::fmt::Debug + ZeroCopySend + Copy + 'static,
    {
        let rel = topic.channel.trim_start_matches('/');
        match self.scenario.granted(rel) {
            Some(_) => Ok(None),
            None => self.bus.publisher(topic).map(Some),
        }
    }

    /// Tells the supervisor this process has created all its ports (call after every
    /// subscriber and listener exists).
    /// This process's ready-event id: its role's, or `GROUP_ID_BASE + g` for
    /// process `g` of a group role.
    pub fn ready_id(&self) -> usize {
        match self.args.group {
            Some(g) => crate::roles::GROUP_ID_BASE + g,
            None => self.role.id(),
        }
    }

    pub fn notify_ready(&self) -> Result<(), BusError> {
        let name = self.topics.ready_event();
        let notifier = self.bus.notifier(&name)?;
        notifier
            .notify_with_custom_event_id(EventId::new(self.ready_id()))
            .map_err(|e| BusError::port("notify", &name, format!("{e:?}")))?;
        Ok(())
    }

    /// The loop of a lockstep service: announces readiness, then blocks until the
    /// clock or one of `inputs` is notified and calls `on_wake` to drain and step;
    /// returns after the wake-up that delivered the final clock, or on SIGINT/SIGTERM.
    /// Create every subscriber before calling it (their listeners must exist before
    /// readiness is announced).
    pub fn serve<E: From<BusError>>(
        &self,
        clock: &Subscriber<Clock>,
        inputs: Vec<&Listener>,
        mut on_wake: impl FnMut() -> Result<(), E>,
    ) -> Result<(), E> {
        let ws = waitset()?;
        let mut listeners = vec![clock.listener()];
        listeners.extend(inputs);
        let waiter = Waiter::new(&ws, listeners)?;
        self.notify_ready()?;
        loop {
            // Long timeout: the sim may legitimately be busy; liveness is the
            // supervisor's job.
            if waiter.wait(Duration::from_secs(3600))? == WaitOutcome::Terminate {
                return Ok(());
            }
            let mut final_seen = false;
            clock.drain(|c| final_seen |= c.is_final())?;
            on_wake()?;
            if final_seen {
                return Ok(());
            }
        }
    }
}

/// Ends a role process: prints the error chain (`{:#}`) and exits 1 on failure.
pub fn exit_on_error<E: std::fmt::Display>(binary: &str, result: Result<(), E>) {
    if let Err(e) = result {
        eprintln!("{binary}: error: {e:#}");
        std::process::exit(1);
    }
}
