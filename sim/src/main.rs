//! The simulator process: lockstep master. For each frame k it publishes the clock,
//! the states and the clouds due at k, waits (blocking on iceoryx2 events) until every
//! due command of k — and everything the command depends on — has arrived and the
//! recorder is within the lag bound, then integrates k → k+1. A participant later than
//! the scenario's timeout is a fault: a fault event names it and the run aborts.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use aviary_interfaces::bus::{waitset, BusError, ProcessContext, Publisher, WaitOutcome, Waiter};
use aviary_interfaces::msgs::{
    event_kind, quat_to_array, Clock, CloudHeader, Event, Header, RunStats, CLOCK_FINAL, RUN_LEVEL,
};
use aviary_interfaces::roles::Role;
use aviary_interfaces::schedule::Schedule;
use aviary_interfaces::topics::TopicKind;
use aviary_sim::lockstep::{Missing, Progress, Who};
use aviary_sim::scene::world_from_config;
use aviary_sim::vehicle::SimVehicle;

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

/// A lockstep fault (late participant, dead recorder, …).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
struct Fault(String);

fn event(
    vehicle: u32,
    frame: u64,
    stamp: u64,
    kind: u32,
    value: f64,
    source: &str,
    text: &str,
) -> Event {
    Event::new(
        Header::new(vehicle, frame, stamp, 0),
        kind,
        0,
        value,
        source,
        text,
    )
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Sim).context("sim start-up")?;
    let sc = &ctx.scenario;
    let t = &ctx.topics;
    let schedule = Schedule::new(sc);
    let dt = sc.dt();
    let world = world_from_config(&sc.world).context("building the world")?;
    let mut vehicles = sc
        .vehicles
        .iter()
        .enumerate()
        .map(|(i, v)| SimVehicle::new(i as u32, v, sc.seed))
        .collect::<Result<Vec<_>, _>>()?;
    let n = vehicles.len();

    // Inputs (listeners exist before anyone can publish to them).
    let commands = (0..n as u32)
        .map(|v| ctx.bus.subscriber(&t.command(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let perceptions = (0..n as u32)
        .map(|v| ctx.bus.subscriber(&t.perception(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let references = (0..n as u32)
        .map(|v| ctx.bus.subscriber(&t.reference(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let acks = ctx.bus.subscriber(&t.recorder_ack())?;
    let participant_acks = t
        .participants()
        .iter()
        .map(|name| ctx.bus.subscriber(&t.process_ack(name)))
        .collect::<Result<Vec<_>, _>>()?;
    let start = ctx.bus.listener(&t.start_event())?;
    // Outputs.
    let mut clock = ctx.bus.publisher(&t.clock())?;
    let mut run_events = ctx.bus.publisher(&t.run_events())?;
    let mut stats_pub = ctx.bus.publisher(&t.stats())?;
    let mut states = (0..n as u32)
        .map(|v| ctx.bus.publisher(&t.state(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut clouds = (0..n as u32)
        .map(|v| ctx.bus.cloud_publisher(&t.cloud(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut events = (0..n as u32)
        .map(|v| ctx.bus.publisher(&t.vehicle_events(v)))
        .collect::<Result<Vec<_>, _>>()?;

    let ws = waitset()?;
    let mut listeners = vec![acks.listener()];
    listeners.extend(participant_acks.iter().map(|s| s.listener()));
    listeners.extend(commands.iter().map(|s| s.listener()));
    listeners.extend(perceptions.iter().map(|s| s.listener()));
    listeners.extend(references.iter().map(|s| s.listener()));
    let waiter = Waiter::new(&ws, listeners)?;
    let start_ws = waitset()?;
    let start_waiter = Waiter::new(&start_ws, vec![&start])?;

    ctx.notify_ready()?;
    // Wait for the supervisor's go (every process has its ports).
    match start_waiter.wait(Duration::from_secs(120))? {
        WaitOutcome::Notified => {}
        WaitOutcome::Terminate => return Ok(()),
        WaitOutcome::TimedOut => bail!("no start signal from the supervisor within 120 s"),
    }

    let timeout = Duration::from_secs_f64(sc.lockstep.timeout_s);
    let mut progress = Progress::new(n).with_participants(t.participants());
    // Who publishes each vehicle's commands (named in rejections).
    let command_source: Vec<String> = (0..n)
        .map(|v| {
            sc.granted(&t.command(v as u32).relative())
                .map_or_else(|| Role::Control.name().to_string(), |p| p.name.clone())
        })
        .collect();
    // Outputs handed over to custom processes blame them when late.
    for out in progress.outputs.clone() {
        for v in 0..n {
            let topic = t.of_spec::<()>(out.spec, Some(v as u32), None);
            if let Some(p) = sc.granted(topic.relative()) {
                progress.set_owner(out.spec.kind, v, Who::Process(p.name.clone()));
            }
        }
    }
    let mut published_clocks: VecDeque<u64> = VecDeque::new();
    let mut pending_cmd: Vec<Option<aviary_interfaces::msgs::AttitudeThrust>> = vec![None; n];
    let mut points: Vec<[f32; 3]> = Vec::with_capacity(sc.max_cloud_points());
    let mut last_goal_frame: Option<u64> = None;
    let settle_frames = (sc.sim.settle_s * sc.sim.physics_hz).round() as u64;
    let goal_tol = sc.success.goal_tolerance;

    // Contacts and clearance of the start poses (the frame-0 states report them).
    for i in 0..n {
        if vehicles[i].update_contact(&world) {
            let v = &vehicles[i];
            let text = format!(
                "{} starts in contact (clearance {:.3} m)",
                v.name, v.clearance
            );
            events[i].publish(event(
                v.index,
                0,
                0,
                event_kind::COLLISION,
                v.clearance,
                "sim",
                &text,
            ))?;
        }
    }

    let wall0 = Instant::now();
    let (mut physics_ns, mut camera_ns, mut publish_ns, mut wait_ns) = (0u128, 0u128, 0u128, 0u128);
    let mut sync_samples: Vec<u64> = Vec::new();
    let mut frame = 0u64;
    let final_frame = schedule.final_frame;

    // Receives everything pending and updates `progress`; invalid commands are faults
    // reported as events (the previous setpoint stays).
    macro_rules! drain {
        () => {{
            acks.drain(|a| progress.recorder = Some(a.header.frame))?;
            for (i, p) in participant_acks.iter().enumerate() {
                p.drain(|a| progress.participants[i] = Some(a.header.frame))?;
            }
            for v in 0..n {
                perceptions[v]
                    .drain(|m| progress.observe(TopicKind::Perception, v, m.header.frame))?;
                references[v]
                    .drain(|m| progress.observe(TopicKind::Reference, v, m.header.frame))?;
                commands[v].drain(|m| {
                    progress.observe(TopicKind::Command, v, m.header.frame);
                    pending_cmd[v] = Some(m);
                })?;
            }
        }};
    }

    loop {
        let stamp = schedule.stamp_ns(frame);
        let all_done = vehicles.iter().all(|v| v.goal_reached_at.is_some());
        let settled = all_done && last_goal_frame.is_some_and(|g| frame >= g + settle_frames);
        let is_final = frame >= final_frame || settled;

        if is_final {
            // Everyone must answer everything published, then the final clock.
            let need_rec = published_clocks.back().copied();
            wait_until(
                &waiter,
                timeout,
                &mut wait_ns,
                || {
                    drain!();
                    Ok(progress.missing(&schedule, frame, need_rec, true))
                },
                &mut run_events,
                frame,
                stamp,
            )?;
            let wall = wall0.elapsed();
            sync_samples.sort_unstable();
            let pct = |p: f64| {
                sync_samples
                    .get(((sync_samples.len() as f64 - 1.0) * p).round() as usize)
                    .copied()
                    .unwrap_or(0)
            };
            stats_pub.publish(RunStats {
                header: Header::new(RUN_LEVEL, frame, stamp, 0),
                frames: frame,
                wall_ns: wall.as_nanos() as u64,
                sim_ns: stamp,
                physics_ns: physics_ns as u64,
                camera_ns: camera_ns as u64,
                publish_ns: publish_ns as u64,
                wait_ns: wait_ns as u64,
                sync_frames: sync_samples.len() as u64,
                sync_p50_ns: pct(0.5),
                sync_p99_ns: pct(0.99),
            })?;
            clock.publish(Clock {
                header: Header::new(RUN_LEVEL, frame, stamp, 0),
                dt_ns: schedule.dt_ns,
                final_frame: frame,
                flags: CLOCK_FINAL,
                pad: 0,
            })?;
            // The recorder acknowledges a complete file with frame u64::MAX, the custom
            // participants the final frame.
            wait_until(
                &waiter,
                timeout * 3,
                &mut wait_ns,
                || {
                    drain!();
                    Ok(progress.final_ack_missing(frame))
                },
                &mut run_events,
                frame,
                stamp,
            )?;
            eprintln!(
                "aviary-sim: {} frames ({:.2} s simulated) in {:.2} s wall",
                frame,
                stamp as f64 * 1e-9,
                wall.as_secs_f64()
            );
            return Ok(());
        }

        // 0. Real-time pacing: frame k goes out at wall time k·dt after the start.
        if sc.sim.realtime {
            let due = wall0 + Duration::from_nanos(stamp);
            loop {
                let left = due.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    break;
                }
                if waiter.wait(left)? == WaitOutcome::Terminate {
                    bail!("terminated at frame {frame}");
                }
            }
        }

        // 1. Publish what is due at k.
        let t_pub = Instant::now();
        if schedule.publishes_at(frame) {
            clock.publish(Clock {
                header: Header::new(RUN_LEVEL, frame, stamp, 0),
                dt_ns: schedule.dt_ns,
                final_frame,
                flags: 0,
                pad: 0,
            })?;
            published_clocks.push_back(frame);
            if Schedule::due(schedule.state_period, frame) {
                for v in &vehicles {
                    states[v.index as usize].publish(v.state_message(frame, stamp))?;
                }
            }
            for v in vehicles.iter_mut() {
                let i = v.index as usize;
                if Schedule::due(schedule.camera_period(i), frame) {
                    let tc = Instant::now();
                    points.clear();
                    v.capture(&world, &mut points);
                    camera_ns += tc.elapsed().as_nanos();
                    let pose = v.pose();
                    let header = CloudHeader {
                        header: Header::new(v.index, frame, stamp, 2),
                        sensor_position: pose.translation.vector.into(),
                        sensor_attitude: quat_to_array(&pose.rotation),
                        width: v.camera.params().width,
                        height: v.camera.params().height,
                        range_max: v.camera.params().range_max,
                    };
                    clouds[i].publish(header, &points)?;
                }
            }
        }
        publish_ns += t_pub.elapsed().as_nanos();

        // 2. Wait for every due output of k (and the recorder's lag bound).
        let acked = progress.slowest_ack();
        while published_clocks
            .front()
            .is_some_and(|f| acked.is_some_and(|a| a >= *f))
        {
            published_clocks.pop_front();
        }
        let need_rec = if frame >= schedule.max_lag {
            let limit = frame - schedule.max_lag;
            published_clocks
                .iter()
                .take_while(|f| **f <= limit)
                .last()
                .copied()
        } else {
            None
        };
        let control_frame = Schedule::due(schedule.control_period, frame);
        if control_frame || need_rec.is_some() {
            wait_until(
                &waiter,
                timeout,
                &mut wait_ns,
                || {
                    drain!();
                    Ok(progress.missing(&schedule, frame, need_rec, false))
                },
                &mut run_events,
                frame,
                stamp,
            )?;
        }
        if control_frame {
            // From before the state went out to every command back.
            sync_samples.push(t_pub.elapsed().as_nanos() as u64);
        }

        // 3. Apply commands (validated; a bad one is a fault event, the old setpoint stays).
        for v in vehicles.iter_mut() {
            let i = v.index as usize;
            if let Some(cmd) = pending_cmd[i].take() {
                if let Err(e) = v.apply_command(&cmd) {
                    let text = format!(
                        "rejected command of vehicle {} at frame {frame}: {e}",
                        v.index
                    );
                    eprintln!("aviary-sim: {text}");
                    run_events.publish(event(
                        v.index,
                        frame,
                        stamp,
                        event_kind::FAULT,
                        0.0,
                        command_source[i].as_str(),
                        &text,
                    ))?;
                }
            }
        }

        // 4. Integrate k → k+1 and detect contacts and goals.
        let tp = Instant::now();
        for v in vehicles.iter_mut() {
            v.step(dt)
                .with_context(|| format!("integrating vehicle {}", v.index))?;
        }
        physics_ns += tp.elapsed().as_nanos();
        frame += 1;
        let stamp = schedule.stamp_ns(frame);
        for i in 0..n {
            let started = vehicles[i].update_contact(&world);
            if started {
                let v = &vehicles[i];
                let text = format!(
                    "{} collided (clearance {:.3} m ≤ radius {:.3} m)",
                    v.name, v.clearance, v.params.radius
                );
                events[i].publish(event(
                    v.index,
                    frame,
                    stamp,
                    event_kind::COLLISION,
                    v.clearance,
                    "sim",
                    &text,
                ))?;
            }
            // Vehicle–vehicle contacts.
            for j in (i + 1)..n {
                let d = (vehicles[i].state.position - vehicles[j].state.position).norm();
                if d <= vehicles[i].params.radius + vehicles[j].params.radius {
                    let text = format!(
                        "{} and {} collided (distance {d:.3} m)",
                        vehicles[i].name, vehicles[j].name
                    );
                    events[i].publish(event(
                        i as u32,
                        frame,
                        stamp,
                        event_kind::COLLISION,
                        d,
                        "sim",
                        &text,
                    ))?;
                }
            }
            let v = &mut vehicles[i];
            if v.goal_reached_at.is_none() && (v.state.position - v.goal).norm() <= goal_tol {
                v.goal_reached_at = Some(frame);
                last_goal_frame = Some(frame);
                let secs = stamp as f64 * 1e-9;
                let text = format!("{} reached its goal at t = {secs:.2} s", v.name);
                events[i].publish(event(
                    v.index,
                    frame,
                    stamp,
                    event_kind::GOAL_REACHED,
                    secs,
                    "sim",
                    &text,
                ))?;
            }
            if !v.state.is_finite() {
                bail!(
                    "vehicle {} state became non-finite at frame {frame}",
                    v.index
                );
            }
        }
    }
}

/// Blocks until `check` reports nothing missing. On timeout publishes a fault event
/// naming the late process and fails.
fn wait_until(
    waiter: &Waiter<'_>,
    timeout: Duration,
    wait_ns: &mut u128,
    mut check: impl FnMut() -> Result<Option<Missing>, BusError>,
    run_events: &mut Publisher<Event>,
    frame: u64,
    stamp: u64,
) -> Result<()> {
    let t0 = Instant::now();
    let deadline = t0 + timeout;
    let result = loop {
        let Some(missing) = check()? else {
            break Ok(());
        };
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            let text = format!(
                "{} is late: no {} after {:.1} s",
                missing.role,
                missing,
                timeout.as_secs_f64()
            );
            let _ = run_events.publish(event(
                RUN_LEVEL,
                frame,
                stamp,
                event_kind::FAULT,
                frame as f64,
                missing.role.name(),
                &text,
            ));
            break Err(Fault(text).into());
        }
        match waiter.wait(left)? {
            WaitOutcome::Terminate => break Err(anyhow::anyhow!("terminated at frame {frame}")),
            WaitOutcome::Notified | WaitOutcome::TimedOut => {}
        }
    };
    *wait_ns += t0.elapsed().as_nanos();
    result
}
