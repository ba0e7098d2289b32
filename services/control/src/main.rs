//! The control process: the SMC + differential-flatness tracking controller for every
//! vehicle. At each control frame k it takes the state of k and the reference of the
//! last planning frame ≤ k and publishes the attitude-thrust command stamped k (the
//! sim waits for it). Blocks on events; exits on the final clock.
//!
//! The per-frame logic is [`ControlNode`] (no IPC; `aviary resim` runs the same code);
//! this file only wires it to the bus.

use anyhow::{Context, Result};
use aviary_control::node::ControlNode;
use aviary_interfaces::bus::{exit_on_error, ProcessContext};
use aviary_interfaces::roles::Role;

fn main() {
    exit_on_error("aviary-control", run());
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Control).context("control start-up")?;
    let t = &ctx.topics;
    let n = t.vehicles();
    let mut node = ControlNode::new(&ctx.scenario)?;

    let clock = ctx.bus.subscriber(&t.clock())?;
    let states = (0..n)
        .map(|v| ctx.bus.subscriber(&t.state(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let refs = (0..n)
        .map(|v| ctx.bus.subscriber(&t.reference(v)))
        .collect::<Result<Vec<_>, _>>()?;
    // A vehicle whose command is granted to a custom process is flown by it.
    let mut cmds = (0..n)
        .map(|v| ctx.owned_publisher(&t.command(v)))
        .collect::<Result<Vec<_>, _>>()?;

    let mut inputs: Vec<_> = states.iter().map(|s| s.listener()).collect();
    inputs.extend(refs.iter().map(|s| s.listener()));

    ctx.serve(&clock, inputs, || -> Result<()> {
        for v in 0..n as usize {
            let Some(cmd) = cmds[v].as_mut() else {
                continue;
            };
            let mut pushed = Ok(());
            states[v].drain(|s| pushed = pushed.and(node.push_state(v, s)))?;
            refs[v].drain(|r| pushed = pushed.and(node.push_reference(v, r)))?;
            pushed?;
            while let Some(command) = node.next_output(v)? {
                cmd.publish(command)?;
            }
        }
        Ok(())
    })
}
