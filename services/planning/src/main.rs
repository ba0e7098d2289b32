//! The planning process: the scenario's `[strategy]` for every vehicle. At each
//! planning frame k it takes the state of k and the strategy's observation of the last
//! camera frame ≤ k (`Perception` for `reactive_ch5`, `Obstacles` for `reactive_ch4`),
//! steps the strategy and publishes its command stamped k (`reference` / `steering`),
//! its recorded diagnostic (`avoidance`) and its events. Blocks on events; exits on the
//! final clock.
//!
//! The per-frame logic is [`StrategyNode`] (no IPC; `aviary resim` runs the same code);
//! the strategy type comes from the registry ([`strategies::visit`]); this file only
//! wires it to the bus.

use anyhow::{bail, Context, Result};
use aviary_interfaces::bus::{exit_on_error, ProcessContext, Publisher};
use aviary_interfaces::msgs::AvoidanceState;
use aviary_interfaces::roles::Role;
use aviary_interfaces::topics::TopicKind;
use aviary_planning::strategies::{self, StrategyVisitor};
use aviary_planning::{Diagnostic, Strategy, StrategyNode};

fn main() {
    exit_on_error("aviary-planning", run());
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Planning).context("planning start-up")?;
    let kind = ctx.scenario.strategy.kind.clone();
    strategies::visit(&ctx.scenario, Serve(&ctx))
        .context("planning strategy")?
        .with_context(|| format!("planning ({kind})"))
}

/// Serves the scenario's strategy type.
struct Serve<'a>(&'a ProcessContext);

impl StrategyVisitor for Serve<'_> {
    type Output = Result<()>;

    fn visit<S: Strategy>(self) -> Result<()> {
        serve::<S>(self.0)
    }
}

/// Publishers of the recorded diagnostics, per vehicle, where the topic table says the
/// topic exists.
struct Diagnostics {
    avoidance: Vec<Option<Publisher<AvoidanceState>>>,
}

impl Diagnostics {
    fn open(ctx: &ProcessContext) -> Result<Self> {
        let t = &ctx.topics;
        let avoidance = (0..t.vehicles())
            .map(|v| match t.vehicle_spec(TopicKind::Avoidance, v) {
                Some(_) => ctx.bus.publisher(&t.avoidance(v)).map(Some),
                None => Ok(None),
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { avoidance })
    }

    fn publish(&mut self, v: usize, d: Diagnostic) -> Result<()> {
        match d {
            Diagnostic::Avoidance(m) => match self.avoidance.get_mut(v).and_then(Option::as_mut) {
                Some(p) => p.publish(m)?,
                None => bail!("vehicle {v}: no `avoidance` topic for this strategy"),
            },
            other => bail!("vehicle {v}: no topic for diagnostic {other:?}"),
        }
        Ok(())
    }
}

fn serve<S: Strategy>(ctx: &ProcessContext) -> Result<()> {
    let t = &ctx.topics;
    let n = t.vehicles();
    let mut node = StrategyNode::<S>::new(&ctx.scenario)?;

    let clock = ctx.bus.subscriber(&t.clock())?;
    let states = (0..n)
        .map(|v| ctx.bus.subscriber(&t.state(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let observations = (0..n)
        .map(|v| ctx.bus.subscriber(&S::observation_topic(t, v)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut commands = (0..n)
        .map(|v| ctx.owned_publisher(&S::command_topic(t, v)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut diagnostics = Diagnostics::open(ctx)?;
    let mut events = (0..n)
        .map(|v| ctx.bus.publisher(&t.vehicle_events(v)))
        .collect::<Result<Vec<_>, _>>()?;

    let mut inputs: Vec<_> = states.iter().map(|s| s.listener()).collect();
    inputs.extend(observations.iter().map(|s| s.listener()));

    ctx.serve(&clock, inputs, || -> Result<()> {
        for v in 0..n as usize {
            // A vehicle whose command is granted to a custom process is planned by it.
            let Some(command) = commands[v].as_mut() else {
                continue;
            };
            let mut pushed = Ok(());
            states[v].drain(|s| pushed = pushed.and(node.push_state(v, s)))?;
            observations[v].drain(|o| pushed = pushed.and(node.push_observation(v, o)))?;
            pushed?;
            while let Some(out) = node.next_output(v)? {
                // The diagnostic first: everything of frame k is out once the sim,
                // which waits for the command, moves on.
                if let Some(d) = out.diagnostic {
                    diagnostics.publish(v, d)?;
                }
                command.publish(out.command)?;
                for e in [out.mode_switch, out.fault].into_iter().flatten() {
                    events[v].publish(e)?;
                }
            }
        }
        Ok(())
    })
}
