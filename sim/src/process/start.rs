//! Start-up of the sim process: the world and the vehicles of the scenario, the
//! supervisor's go, and who is blamed for which lockstep output.

use std::time::Duration;

use anyhow::{bail, Context, Result};
use aviary_interfaces::bus::{WaitOutcome, Waiter};
use aviary_interfaces::roles::Role;
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::schedule::Schedule;
use aviary_interfaces::topics::Topics;
use aviary_sim::lockstep::{Progress, Who};
use aviary_sim::scene::world_from_config;
use aviary_sim::vehicle::SimVehicle;
use aviary_sim::world::World;

/// How long the supervisor may take to start the run.
const START_TIMEOUT: Duration = Duration::from_secs(120);

/// What is simulated: the schedule, the world and the vehicles.
pub struct Sim {
    pub schedule: Schedule,
    pub world: World,
    pub vehicles: Vec<SimVehicle>,
}

impl Sim {
    /// The world and the vehicles of `sc`, hovering at their starts.
    pub fn new(sc: &Scenario) -> Result<Sim> {
        let schedule = Schedule::new(sc);
        let world = world_from_config(&sc.world).context("building the world")?;
        let vehicles = sc
            .vehicles
            .iter()
            .enumerate()
            .map(|(i, v)| SimVehicle::new(i as u32, v, sc.seed))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Sim {
            schedule,
            world,
            vehicles,
        })
    }
}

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
    let mut progress = Progress::new(n).with_participants(t.participants());
    for out in progress.outputs.clone() {
        for v in 0..n {
            let topic = t.of_spec::<()>(out.spec, Some(v as u32), None);
            if let Some(p) = sc.granted(topic.relative()) {
                progress.set_owner(out.spec.kind, v, Who::Process(p.name.clone()));
            }
        }
    }
    progress
}

/// Who publishes each of the `n` vehicles' commands (named in rejections).
pub fn command_sources(sc: &Scenario, t: &Topics, n: usize) -> Vec<String> {
    (0..n)
        .map(|v| {
            sc.granted(t.command(v as u32).relative())
                .map_or_else(|| Role::Control.name().to_string(), |p| p.name.clone())
        })
        .collect()
}
