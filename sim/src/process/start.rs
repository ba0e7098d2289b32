//! Start-up of the sim process: the world and the vehicles of the scenario, the
//! supervisor's go, and who is blamed for which lockstep output.

use std::time::Duration;

use anyhow::{bail, Result};
use aviary_interfaces::bus::{WaitOutcome, Waiter};
use aviary_interfaces::roles::Role;
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::topics::{Publisher, Topics};
use aviary_sim::lockstep::{Progress, Who};
pub use aviary_sim::scene::Sim;

/// How long the supervisor may take to start the run.
const START_TIMEOUT: Duration = Duration::from_secs(120);

/// Blocks until the supervisor's go; `false` when termination was requested first.
pub fn wait_for_start(start: &Waiter<'_>) -> Result<bool> {
    match start.wait(START_TIMEOUT)? {
        WaitOutcome::Notified => Ok(true),
        WaitOutcome::Terminate => Ok(false),
        WaitOutcome::TimedOut => bail!(
            "no start signal from the supervisor within {} s",
            START_TIMEOUT.as_secs()
        ),
    }
}

/// Lockstep bookkeeping for `n` vehicles: outputs handed over to custom processes
/// blame them when late.
pub fn progress(sc: &Scenario, t: &Topics, n: usize) -> Progress {
    let setups: Vec<_> = (0..n).map(|v| sc.vehicle_setup(v)).collect();
    let mut progress = Progress::for_setups(&setups).with_participants(t.participants());
    for out in progress.outputs.clone() {
        for v in (0..n).filter(|v| out.applies[*v]) {
            let topic = t.of_spec::<()>(out.spec, Some(v as u32), None);
            if let Some(p) = sc.granted(topic.relative()) {
                progress.set_owner(out.spec.kind, v, Who::Process(p.name.clone()));
            }
        }
        if let Publisher::Group(role) = out.spec.publisher {
            for (index, (first, count)) in sc.consensus_groups().into_iter().enumerate() {
                let who = Who::Group {
                    role,
                    index,
                    first,
                    count,
                };
                for v in first..first + count {
                    progress.set_owner(out.spec.kind, v as usize, who.clone());
                }
            }
        }
    }
    progress
}

/// Who publishes each of the `n` vehicles' commands (named in rejections): a process
/// granted its command row, else the row's role.
pub fn command_sources(sc: &Scenario, t: &Topics, n: usize) -> Vec<String> {
    (0..n as u32)
        .map(|v| {
            let Some(spec) = t.command_spec(v) else {
                return Role::Control.name().to_string();
            };
            let topic = t.of_spec::<()>(spec, Some(v), None);
            sc.granted(topic.relative()).map_or_else(
                || spec.role().unwrap_or(Role::Control).name().to_string(),
                |p| p.name.clone(),
            )
        })
        .collect()
}
