//! The planning role of any [`Strategy`] under resim: [`StrategyNode<S>`], the code the
//! planning process runs, fed the state and the strategy's observation, every output
//! of a step taken as the process publishes it — the command on the strategy's command
//! topic, the recorded diagnostic on its topic, the mode switch and the fault on
//! `/v<i>/events`. Which strategy is the scenario's `[strategy] kind`, looked up in the
//! planning registry (`strategies::visit`), so a strategy registered there needs nothing
//! here unless it observes, commands or diagnoses through a message type resim has not
//! met yet (then [`ResimError::Unsupported`] names it).

use std::any::Any;

use aviary_interfaces::msgs::Stamped;
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::{RunName, TopicKind, Topics};
use aviary_interfaces::zero_copy::as_bytes;
use aviary_planning::node::{PlanningNodeError, PlanningStepError};
use aviary_planning::{Diagnostic, Strategy, StrategyNode, StrategyStepError};

use super::inputs::{Input, OutputTopic};
use super::replayed_node::{put, Outputs, ReplayNode};
use super::wiring::Wiring;
use super::ResimError;

/// The planning node of strategy `S`, with what a resim reads and compares of it.
pub(super) struct StrategyReplay<S: Strategy> {
    node: StrategyNode<S>,
    wiring: Wiring,
}

impl<S: Strategy> StrategyReplay<S> {
    /// The node of `scenario` (every check of the strategy registry) and its wiring:
    /// the strategy's topics in a run of this scenario.
    pub fn new(scenario: &Scenario) -> Result<Self, ResimError> {
        let node = StrategyNode::<S>::new(scenario).map_err(PlanningNodeError::from)?;
        let run = RunName::new("resim").expect("a valid run name");
        let topics = Topics::new(&run, scenario);
        let wiring = Wiring::planning(
            &topics,
            S::KIND,
            S::observation_topic(&topics, 0).kind,
            S::command_topic(&topics, 0).kind,
        )?;
        Ok(StrategyReplay { node, wiring })
    }

    fn unsupported(what: String) -> ResimError {
        ResimError::Unsupported {
            strategy: S::KIND.to_string(),
            what,
        }
    }
}

/// The raw bytes of message `m` of a topic of `kind`, if `m` is of that kind's type.
fn message_bytes<M: Any>(kind: TopicKind, m: &M) -> Option<Vec<u8>> {
    let m: &dyn Any = m;
    aviary_interfaces::with_message_type!(kind, T => {
        m.downcast_ref::<T>().map(|t| as_bytes(t).to_vec())
    }, slice _E, _H => None)
}

impl<S: Strategy> ReplayNode for StrategyReplay<S> {
    fn wiring(&self) -> &Wiring {
        &self.wiring
    }

    fn feed(&mut self, v: usize, input: &Input, out: &mut Outputs) -> Result<(), ResimError> {
        let pushed = match input {
            Input::State(s) => self.node.push_state(v, *s),
            other => match other.message().downcast_ref::<S::Observation>() {
                Some(o) => self.node.push_observation(v, *o),
                None => return Ok(()),
            },
        };
        pushed.map_err(PlanningStepError::from)?;
        while let Some(o) = self.node.next_output(v).map_err(step_error::<S>)? {
            let command = self.wiring.primary;
            let bytes = message_bytes(command.kind(), &o.command)
                .ok_or_else(|| Self::unsupported(format!("encode its command as {command:?}")))?;
            put(out, v, command, o.command.header(), &bytes);
            match o.diagnostic {
                None => {}
                Some(Diagnostic::Avoidance(m)) => {
                    put(out, v, OutputTopic::Avoidance, &m.header, as_bytes(&m))
                }
                Some(other) => {
                    return Err(Self::unsupported(format!("compare diagnostic {other:?}")))
                }
            }
            for (topic, event) in [
                (OutputTopic::ModeSwitch, o.mode_switch),
                (OutputTopic::Fault, o.fault),
            ] {
                if let Some(e) = event {
                    put(out, v, topic, &e.header, as_bytes(&e));
                }
            }
        }
        Ok(())
    }
}

/// A step error of `S`, worded as a resim's.
fn step_error<S: Strategy>(e: StrategyStepError<S::Error>) -> ResimError {
    match e {
        StrategyStepError::UnknownVehicle(u) => PlanningStepError::UnknownVehicle(u).into(),
        e => ResimError::StrategyStep {
            strategy: S::KIND,
            source: Box::new(e),
        },
    }
}
