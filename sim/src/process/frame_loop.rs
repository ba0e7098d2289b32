//! The frame loop of the lockstep master. For each frame k: real-time pacing, publish
//! the clock, the states and the clouds due at k, wait for every due output of k (and
//! the recorder's lag bound), apply the commands, integrate k → k+1 and report contacts
//! and goals. The final frame is [`finish`](super::finish).

use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use aviary_interfaces::bus::{ProcessContext, Waiter};
use aviary_interfaces::msgs::{
    event_kind, frame_id, quat_to_array, Clock, CloudHeader, Header, SwarmHeader, RUN_LEVEL,
};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::schedule::Schedule;
use aviary_sim::frame_events::{after_step, sim_event, start_contacts};
use aviary_sim::frame_timing::FrameTiming;
use aviary_sim::recorder_lag::PublishedClocks;
use aviary_sim::run_end::RunEnd;
use aviary_sim::sensors::cloud_shape;

use super::lockstep_wait::Lockstep;
use super::ports::{Inputs, Outputs};
use super::start::{command_sources, progress, Sim};

/// Everything the frame loop keeps from one frame to the next.
/// The fields [`finish`](super::finish) reads are `pub(super)`.
pub struct FrameLoop<'a> {
    sc: &'a Scenario,
    pub(super) sim: Sim,
    pub(super) lockstep: Lockstep<'a>,
    pub(super) out: Outputs,
    /// Clock frames not yet acknowledged by every participant.
    pub(super) clocks: PublishedClocks,
    end: RunEnd,
    pub(super) timing: FrameTiming,
    /// Who publishes each vehicle's commands (named in rejections).
    command_source: Vec<String>,
    /// Reused buffer of one depth image (sensor frame points).
    points: Vec<[f32; 3]>,
    /// Wall time at which frame 0 started.
    pub(super) wall0: Instant,
}

impl<'a> FrameLoop<'a> {
    /// After the supervisor's go: the lockstep bookkeeping, and the contacts of the
    /// start poses (the frame-0 states report them). Frame 0 starts now.
    pub fn start(
        ctx: &'a ProcessContext,
        mut sim: Sim,
        waiter: Waiter<'a>,
        inputs: &'a Inputs,
        mut out: Outputs,
    ) -> Result<Self> {
        let (sc, t) = (&ctx.scenario, &ctx.topics);
        let n = sim.vehicles.len();
        let lockstep = Lockstep {
            waiter,
            inputs,
            progress: progress(sc, t, n),
            timeout: Duration::from_secs_f64(sc.lockstep.timeout_s),
            heartbeat: ctx.bus.notifier(&t.heartbeat_event())?,
            last_beat: Instant::now(),
        };
        let command_source = command_sources(sc, t, n);
        let end = RunEnd::new(
            sim.schedule.final_frame,
            RunEnd::settle_frames(sc.sim.settle_s, sc.sim.physics_hz),
        );
        out.publish_vehicle_events(&start_contacts(&mut sim.vehicles, &sim.world))?;
        Ok(FrameLoop {
            sc,
            sim,
            lockstep,
            out,
            clocks: PublishedClocks::new(),
            end,
            timing: FrameTiming::new(),
            command_source,
            points: Vec::with_capacity(sc.max_cloud_points()),
            wall0: Instant::now(),
        })
    }

    /// Runs every frame, then the final one.
    pub fn run(mut self) -> Result<()> {
        let mut frame = 0u64;
        loop {
            let stamp = self.sim.schedule.stamp_ns(frame);
            let all_at_goal = self
                .sim
                .vehicles
                .iter()
                .all(|v| v.goal_reached_at.is_some());
            if self.end.is_final(frame, all_at_goal) {
                return self.finish(frame, stamp);
            }
            // 0. Real-time pacing: frame k goes out at wall time k·dt after the start.
            if self.sc.sim.realtime {
                let due = self.wall0 + Duration::from_nanos(stamp);
                self.lockstep.sleep_until(due, frame)?;
            }
            // 1. Publish what is due at k.
            let t_pub = Instant::now();
            self.publish_due(frame, stamp)?;
            self.timing.publish_ns += t_pub.elapsed().as_nanos();
            // 2. Wait for every due output of k (and the recorder's lag bound).
            self.await_outputs(frame, stamp, t_pub)?;
            // 3. Apply commands (validated; a bad one is a fault event, the old
            // setpoint stays).
            self.apply_commands(frame, stamp)?;
            // 4. Integrate k → k+1 and detect contacts and goals.
            self.integrate()?;
            frame += 1;
            self.report_contacts_and_goals(frame)?;
        }
    }

    /// The clock (on a publishing frame), the states and the clouds due at `frame`.
    fn publish_due(&mut self, frame: u64, stamp: u64) -> Result<()> {
        let schedule = &self.sim.schedule;
        if !schedule.publishes_at(frame) {
            return Ok(());
        }
        self.out.clock.publish(Clock {
            header: Header::new(RUN_LEVEL, frame, stamp, 0),
            dt_ns: schedule.dt_ns,
            final_frame: schedule.final_frame,
            flags: 0,
            pad: 0,
        })?;
        self.clocks.push(frame);
        if Schedule::due(schedule.state_period, frame) {
            for v in &self.sim.vehicles {
                if let Some(p) = &mut self.out.states[v.index as usize] {
                    p.publish(v.state_message(frame, stamp))?;
                }
            }
            if let Some(p) = &mut self.out.swarm_state {
                let vehicles = &self.sim.vehicles;
                let n = vehicles.len() as u32;
                let range = self.sc.proximity_range();
                let header = SwarmHeader::part(Header::new(RUN_LEVEL, frame, stamp, 0), 0, n, n);
                p.send_from_fn(header, vehicles.len(), |i| vehicles[i].agent_state(range))?;
            }
        }
        for v in self.sim.vehicles.iter_mut() {
            let i = v.index as usize;
            let Some(cloud) = self.out.clouds[i].as_mut() else {
                continue;
            };
            if !Schedule::due(schedule.camera_period(i), frame) {
                continue;
            }
            let tc = Instant::now();
            self.points.clear();
            v.capture(&self.sim.world, &mut self.points);
            self.timing.camera_ns += tc.elapsed().as_nanos();
            let pose = v.pose();
            let (width, height, range_max) = cloud_shape(&v.sensors);
            let header = CloudHeader {
                header: Header::new(v.index, frame, stamp, frame_id::SENSOR),
                sensor_position: pose.translation.vector.into(),
                sensor_attitude: quat_to_array(&pose.rotation),
                width,
                height,
                range_max,
            };
            cloud.publish(header, &self.points)?;
        }
        Ok(())
    }

    /// Blocks, on a control frame or when the recorder's lag bound is reached, until
    /// every due output of `frame` and the needed acknowledgement are in. A control
    /// frame's round trip since `t_pub` is a sync sample.
    fn await_outputs(&mut self, frame: u64, stamp: u64, t_pub: Instant) -> Result<()> {
        let schedule = &self.sim.schedule;
        self.clocks.release(self.lockstep.progress.slowest_ack());
        let need_rec = self.clocks.recorder_need(frame, schedule.max_lag);
        let control_frame = self.lockstep.progress.lockstep_frame(schedule, frame);
        if control_frame || need_rec.is_some() {
            self.timing.wait_ns += self.lockstep.wait_for(
                self.lockstep.timeout,
                frame,
                stamp,
                &mut self.out.run_events,
                |p| p.missing(schedule, frame, need_rec, false),
            )?;
        }
        if control_frame {
            // From before the state went out to every command back.
            self.timing
                .sync_samples
                .push(t_pub.elapsed().as_nanos() as u64);
        }
        Ok(())
    }

    /// Makes each pending command its vehicle's setpoint; a rejected one is a fault
    /// event naming the command's publisher (the previous setpoint stays).
    fn apply_commands(&mut self, frame: u64, stamp: u64) -> Result<()> {
        for v in self.sim.vehicles.iter_mut() {
            let i = v.index as usize;
            let Some(applied) = self.lockstep.inputs.apply_pending(i, v) else {
                continue;
            };
            if let Err(e) = applied {
                let text = format!(
                    "rejected command of vehicle {} at frame {frame}: {e}",
                    v.index
                );
                eprintln!("aviary-sim: {text}");
                self.out.run_events.publish(sim_event(
                    v.index,
                    frame,
                    stamp,
                    event_kind::FAULT,
                    0.0,
                    self.command_source[i].as_str(),
                    &text,
                ))?;
            }
        }
        Ok(())
    }

    /// One physics step of every vehicle.
    fn integrate(&mut self) -> Result<()> {
        let dt = self.sc.dt();
        let tp = Instant::now();
        for v in self.sim.vehicles.iter_mut() {
            v.step(dt)
                .with_context(|| format!("integrating vehicle {}", v.index))?;
        }
        self.timing.physics_ns += tp.elapsed().as_nanos();
        Ok(())
    }

    /// Publishes the contacts and goals of the vehicles just integrated to `frame`;
    /// fails on a non-finite state (after publishing what came before it).
    fn report_contacts_and_goals(&mut self, frame: u64) -> Result<()> {
        let stamp = self.sim.schedule.stamp_ns(frame);
        let sc = self.sc;
        let found = after_step(
            &mut self.sim.vehicles,
            &self.sim.world,
            &mut self.sim.contacts,
            frame,
            stamp,
            &|v| sc.goal_tolerance(v),
        );
        if found.goal_reached {
            self.end.goal_reached(frame);
        }
        self.out.publish_vehicle_events(&found.events)?;
        match found.non_finite {
            Some(e) => Err(e.into()),
            None => Ok(()),
        }
    }
}
