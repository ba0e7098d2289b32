//! The simulator process: lockstep master. For each frame k it publishes the clock,
//! the states and the clouds due at k, waits (blocking on iceoryx2 events) until every
//! due command of k — and everything the command depends on — has arrived and the
//! recorder is within the lag bound, then integrates k → k+1. A participant later than
//! the scenario's timeout is a fault: a fault event names it and the run aborts.
//!
//! This file only sets up and calls the frame loop: the ports are
//! [`process::ports`], start-up [`process::start`], the frame loop
//! [`process::frame_loop`] and the final frame [`process::finish`].

mod process;

use anyhow::{Context, Result};
use aviary_interfaces::bus::{waitset, ProcessContext, Waiter};
use aviary_interfaces::roles::Role;

use process::frame_loop::FrameLoop;
use process::lockstep_wait::Fault;
use process::ports::Ports;
use process::start::{wait_for_start, Sim};

/// Exit code when a participant was late (a fault).
const EXIT_FAULT: i32 = 3;

fn main() {
    match run() {
        Ok(()) => {}
        Err(e) => {
            eprintln!("aviary-sim: error: {e:#}");
            std::process::exit(if e.downcast_ref::<Fault>().is_some() {
                EXIT_FAULT
            } else {
                1
            });
        }
    }
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Sim).context("sim start-up")?;
    let sim = Sim::new(&ctx.scenario)?;
    // Inputs (listeners exist before anyone can publish to them), then outputs.
    let Ports {
        inputs,
        outputs,
        start,
    } = Ports::open(&ctx, sim.vehicles.len() as u32)?;
    let ws = waitset()?;
    let waiter = Waiter::new(&ws, inputs.listeners())?;
    let start_ws = waitset()?;
    let start_waiter = Waiter::new(&start_ws, vec![&start])?;

    ctx.notify_ready()?;
    if !wait_for_start(&start_waiter)? {
        return Ok(());
    }
    let frames = FrameLoop::start(&ctx, sim, waiter, &inputs, outputs)?;
    frames.run()
}
