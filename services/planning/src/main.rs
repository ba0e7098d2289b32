//! The planning process: the ch5 reactive trajectory generator for every vehicle. At
//! each planning frame k it takes the state of k and the perception of the last camera
//! frame ≤ k, steps the generator, and publishes p_r, v_r, a_r, ψ_r stamped k; mode
//! switches are published as events. Blocks on events; exits on the final clock.
//!
//! The per-frame logic is [`PlanningNode`] (no IPC; `aviary resim` runs the same code);
//! this file only wires it to the bus.

use anyhow::{Context, Result};
use aviary_interfaces::bus::{exit_on_error, ProcessContext};
use aviary_interfaces::roles::Role;
use aviary_planning::node::PlanningNode;

fn main() {
    exit_on_error("aviary-planning", run());
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Planning).context("planning start-up")?;
    let t = &ctx.topics;
    let n = t.vehicles();
    let mut node = PlanningNode::new(&ctx.scenario)?;

    let clock = ctx.bus.subscriber(&t.clock())?;
    let states = (0..n)
        .map(|v| ctx.bus.subscriber(&t.state(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let perceptions = (0..n)
        .map(|v| ctx.bus.subscriber(&t.perception(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut refs = (0..n)
        .map(|v| ctx.owned_publisher(&t.reference(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut events = (0..n)
        .map(|v| ctx.bus.publisher(&t.vehicle_events(v)))
        .collect::<Result<Vec<_>, _>>()?;

    let mut inputs: Vec<_> = states.iter().map(|s| s.listener()).collect();
    inputs.extend(perceptions.iter().map(|s| s.listener()));

    ctx.serve(&clock, inputs, || -> Result<()> {
        for v in 0..n as usize {
            // A vehicle whose reference is granted to a custom process is planned by it.
            let Some(reference) = refs[v].as_mut() else {
                continue;
            };
            let mut pushed = Ok(());
            states[v].drain(|s| pushed = pushed.and(node.push_state(v, s)))?;
            perceptions[v].drain(|p| pushed = pushed.and(node.push_perception(v, p)))?;
            pushed?;
            while let Some(out) = node.next_output(v)? {
                reference.publish(out.reference)?;
                if let Some(e) = out.mode_switch {
                    events[v].publish(e)?;
                }
            }
        }
        Ok(())
    })
}
