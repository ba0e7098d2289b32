//! The three stage processes of the lockstep benchmark, in both variants: the Aviary
//! chain (sensing, planning, control with trivial algorithms) and the bare ring.

use std::time::{Duration, Instant};

use anyhow::{bail, Result};
use aviary_bench::scenario::scenario_for;
use aviary_interfaces::bus::{waitset, Bus, WaitOutcome, Waiter};
use aviary_interfaces::msgs::{
    AttitudeThrust, Header, Perception, Stamped, State, TrajectoryReference,
};
use aviary_interfaces::topics::{RunName, Topic, Topics};
use iceoryx2::prelude::*;

use crate::iox::{event, io, node};
use crate::process::announce_ready;

/// A message or wake-up later than this is lost (the benchmark fails).
pub const TIMEOUT: Duration = Duration::from_secs(5);

/// Ring event ids are frame numbers modulo this (iceoryx2's default
/// `event_id_max_value` is 255).
pub const EVENT_IDS: u64 = 256;

/// The topics of the chain in namespace `run` (the default scenario's vehicle 0).
pub fn chain_topics(run: &RunName) -> Result<Topics> {
    Ok(Topics::new(run, &scenario_for(1)?))
}

/// Name of the ring's `i`-th event service (`ring/0`: sim → stage 1, …, `ring/3`:
/// stage 3 → sim).
pub fn ring_event(i: u32) -> String {
    format!("ring/{i}")
}

/// The sim's state of `frame`.
pub fn state(frame: u64) -> State {
    State {
        header: Header::new(0, frame, frame * 1_000_000, 0),
        position: [frame as f64, 0.0, 0.0],
        ..State::default()
    }
}

/// Sensing with a trivial algorithm: copies the position into the distance.
fn sense(s: &State) -> Perception {
    Perception {
        header: Header::new(0, s.header.frame, s.header.stamp_ns, 0),
        distance: s.position[0],
        ..Perception::default()
    }
}

/// Planning with a trivial algorithm: copies the distance into the position.
fn plan(p: &Perception) -> TrajectoryReference {
    TrajectoryReference {
        header: Header::new(0, p.header.frame, p.header.stamp_ns, 0),
        position: [p.distance, 0.0, 0.0],
        ..TrajectoryReference::default()
    }
}

/// Control with a trivial algorithm: copies the position into the thrust.
fn control(r: &TrajectoryReference) -> AttitudeThrust {
    AttitudeThrust {
        header: Header::new(0, r.header.frame, r.header.stamp_ns, 0),
        thrust: r.position[0],
        ..AttitudeThrust::default()
    }
}

/// Whether the command that came back is frame `frame`'s, through every stage.
pub fn command_matches(c: &AttitudeThrust, frame: u64) -> bool {
    c.header.frame == frame && c.thrust == frame as f64
}

/// One chain stage: wakes on `input`, publishes `step(input)` on `output`, for frames
/// `0..count` in order.
fn serve<I, O>(
    bus: &Bus,
    input: &Topic<I>,
    output: &Topic<O>,
    count: u64,
    step: fn(&I) -> O,
) -> Result<()>
where
    I: Stamped + std::fmt::Debug + ZeroCopySend + Copy + 'static,
    O: Stamped + std::fmt::Debug + ZeroCopySend + Copy + 'static,
{
    let sub = bus.subscriber(input)?;
    let mut publisher = bus.publisher(output)?;
    let ws = waitset()?;
    let waiter = Waiter::new(&ws, vec![sub.listener()])?;
    announce_ready()?;
    let mut next = 0;
    while next < count {
        match waiter.wait(TIMEOUT)? {
            WaitOutcome::Notified => {}
            WaitOutcome::TimedOut => bail!("no input within {TIMEOUT:?} (lost)"),
            WaitOutcome::Terminate => bail!("interrupted"),
        }
        while let Some(msg) = sub.receive()? {
            let frame = msg.header().frame;
            if frame != next {
                bail!("expected frame {next}, got {frame}: lost or reordered");
            }
            publisher.publish(step(&msg))?;
            next += 1;
        }
    }
    Ok(())
}

/// Chain stage `stage` (1 sensing, 2 planning, 3 control) in namespace `run`.
pub fn chain_stage(run: &RunName, stage: u32, count: u64) -> Result<()> {
    let t = chain_topics(run)?;
    match stage {
        1 => serve(
            &Bus::open(run, "sensing")?,
            &t.state(0),
            &t.perception(0),
            count,
            sense,
        ),
        2 => serve(
            &Bus::open(run, "planning")?,
            &t.perception(0),
            &t.reference(0),
            count,
            plan,
        ),
        3 => serve(
            &Bus::open(run, "control")?,
            &t.reference(0),
            &t.command(0),
            count,
            control,
        ),
        _ => bail!("no chain stage {stage} (1–3)"),
    }
}

/// Ring stage `stage` (1–3) in namespace `run`: wakes on `ring/<stage-1>`, notifies
/// `ring/<stage>` with the same event id, for frames `0..count` in order.
pub fn ring_stage(run: &RunName, stage: u32, count: u64) -> Result<()> {
    if !(1..=3).contains(&stage) {
        bail!("no ring stage {stage} (1–3)");
    }
    let node = node(run, &format!("ring-{stage}"))?;
    let listener = io(
        "create listener",
        event(&node, &ring_event(stage - 1))?
            .listener_builder()
            .create(),
    )?;
    let notifier = io(
        "create notifier",
        event(&node, &ring_event(stage))?
            .notifier_builder()
            .create(),
    )?;
    announce_ready()?;
    let mut next = 0u64;
    let mut ids = Vec::with_capacity(4);
    let mut since = Instant::now();
    while next < count {
        io(
            "wait",
            listener.timed_wait(|a| ids.push(a.id.as_value()), TIMEOUT),
        )?;
        if ids.is_empty() {
            if since.elapsed() >= TIMEOUT {
                bail!("no wake-up within {TIMEOUT:?} (lost)");
            }
            continue;
        }
        for id in ids.drain(..) {
            if id as u64 != next % EVENT_IDS {
                bail!(
                    "expected event {}, got {id}: lost or reordered",
                    next % EVENT_IDS
                );
            }
            io(
                "notify",
                notifier.notify_with_custom_event_id(EventId::new(id)),
            )?;
            next += 1;
        }
        since = Instant::now();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trivial_chain_carries_the_frame_through() {
        for frame in [0, 1, 12345] {
            let c = control(&plan(&sense(&state(frame))));
            assert!(command_matches(&c, frame));
            assert!(!command_matches(&c, frame + 1));
        }
    }
}
