//! The in-process runner: a scenario's whole process group — sim, sensing, planning and
//! (for quadrotors) control, or for a swarm run sim and consensus — stepped frame by
//! frame in one thread, through the same pure nodes the processes run, with no shared
//! memory and no processes. It keeps the lockstep's order of frame k: the sim publishes
//! the states and clouds due at k, sensing answers each cloud, planning each planning
//! frame, control each control frame (a swarm run: every consensus process each
//! consensus frame), the sim applies the newest command and integrates k → k+1. Golden
//! and property tests use it (`tests/e2e/in_process.rs` proves its messages equal a
//! real run's recording, header `seq` aside); it needs no run namespace.
//!
//! ```text
//! Sim ──State, cloud──▶ SensingNode ──Perception/Obstacles──▶ StrategyNode<S>
//!  ▲                                                               │ command
//!  └──────── apply (AttitudeThrust ◀─ ControlNode ◀─ reference) ◀──┘ (or directly)
//!
//! Sim ──swarm/state──▶ ConsensusGroup (beacons → join → law) ──swarm/acceleration──▶ Sim
//! ```
//!
//! Every message goes into a [`Trace`] as its topic row, vehicle, frame and bytes (`seq`
//! 0), so a test reads it as it would read a recording; a swarm slice goes in as one
//! message per element, under the agent it is for.

use std::any::Any;

use aviary_control::node::{ControlNode, ControlNodeError};
use aviary_interfaces::msgs::{
    frame_id, quat_to_array, AgentState, CloudHeader, Event, Header, Stamped, State, SwarmHeader,
    TrajectoryReference, RUN_LEVEL,
};
use aviary_interfaces::roles::Role;
use aviary_interfaces::scenario::{Scenario, ScenarioError};
use aviary_interfaces::schedule::{Schedule, UnknownVehicle};
use aviary_interfaces::topics::{RunName, TopicKind, Topics};
use aviary_interfaces::zero_copy::{as_bytes, PlainOldDataWithoutPadding};
use aviary_planning::strategies::{self, StrategyVisitor};
use aviary_planning::{Diagnostic, Strategy, StrategyNode};
use aviary_sensing::{SensingNode, SensingOutput};
use aviary_sim::frame_events::{after_step, start_contacts, VehicleEvent};
use aviary_sim::run_end::RunEnd;
use aviary_sim::scene::{Sim, SimBuildError};
use aviary_sim::vehicle::SimVehicle;

use crate::consensus_group::{ConsensusGroup, ConsensusGroupError};
use aviary_sim::sensors::cloud_shape;

/// Why the in-process group could not be built or stepped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum InProcessError {
    /// The scenario (a strategy or sensing table).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The sim's world or vehicles.
    #[error(transparent)]
    Sim(#[from] SimBuildError),
    /// The control role's parameters.
    #[error(transparent)]
    Control(#[from] ControlNodeError),
    /// A node was handed a vehicle it does not have.
    #[error(transparent)]
    UnknownVehicle(#[from] UnknownVehicle),
    /// The consensus processes of a swarm run.
    #[error(transparent)]
    Consensus(#[from] ConsensusGroupError),
    /// A step failed (the strategy's error, a rejected command, a non-finite state).
    #[error("frame {frame}: {detail}")]
    Step {
        /// Frame of the failure.
        frame: u64,
        /// What failed.
        detail: String,
    },
}

/// One message as a process would have published it.
#[derive(Debug, Clone, PartialEq)]
pub struct TracedMessage {
    /// Its topic row.
    pub kind: TopicKind,
    /// Its vehicle.
    pub vehicle: u32,
    /// Its header's frame.
    pub frame: u64,
    /// The message's bytes (`header.seq` = 0; clouds: none).
    pub bytes: Vec<u8>,
}

/// Every message of a run, in publishing order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// The messages.
    pub messages: Vec<TracedMessage>,
    /// The final frame (nothing is published at it).
    pub final_frame: u64,
}

impl Trace {
    fn push<T: PlainOldDataWithoutPadding + Stamped>(&mut self, kind: TopicKind, msg: &T) {
        let h = msg.header();
        self.messages.push(TracedMessage {
            kind,
            vehicle: h.vehicle,
            frame: h.frame,
            bytes: as_bytes(msg).to_vec(),
        });
    }

    /// One message per element of each swarm part, under its agent.
    fn push_parts<E: PlainOldDataWithoutPadding>(
        &mut self,
        kind: TopicKind,
        parts: &[(SwarmHeader, Vec<E>)],
    ) {
        for (h, elements) in parts {
            self.messages
                .extend(elements.iter().enumerate().map(|(k, e)| TracedMessage {
                    kind,
                    vehicle: h.first + k as u32,
                    frame: h.header.frame,
                    bytes: as_bytes(e).to_vec(),
                }));
        }
    }

    /// The messages of `kind` and `vehicle`, decoded.
    pub fn of<T: PlainOldDataWithoutPadding + Copy>(
        &self,
        kind: TopicKind,
        vehicle: u32,
    ) -> Vec<T> {
        self.messages
            .iter()
            .filter(|m| m.kind == kind && m.vehicle == vehicle)
            .filter_map(|m| decode(&m.bytes))
            .collect()
    }
}

fn decode<T: PlainOldDataWithoutPadding + Copy>(bytes: &[u8]) -> Option<T> {
    (bytes.len() == std::mem::size_of::<T>()).then(|| {
        // SAFETY: T is plain old data without padding and `bytes` has its size; the read
        // is unaligned.
        unsafe { std::ptr::read_unaligned(bytes.as_ptr().cast::<T>()) }
    })
}

/// What a planning step hands on: the command goes to control (a reference) or to the
/// sim (the model's command message).
type Command = Box<dyn Any>;

/// The planning role for the scenario's strategy type, behind one object-safe face.
trait PlanningRole {
    fn push_state(&mut self, v: usize, state: State) -> Result<(), UnknownVehicle>;
    /// Hands vehicle `v`'s sensing output to the strategy (the message it observes).
    fn push_sensing(&mut self, v: usize, out: &SensingOutput) -> Result<(), UnknownVehicle>;
    /// Every due step of vehicle `v`: traces its messages, returns its commands.
    fn drain(&mut self, v: usize, trace: &mut Trace) -> Result<Vec<Command>, String>;
}

struct Planning<S: Strategy> {
    node: StrategyNode<S>,
    command_kind: TopicKind,
}

impl<S: Strategy> PlanningRole for Planning<S> {
    fn push_state(&mut self, v: usize, state: State) -> Result<(), UnknownVehicle> {
        self.node.push_state(v, state)
    }

    fn push_sensing(&mut self, v: usize, out: &SensingOutput) -> Result<(), UnknownVehicle> {
        // The message the strategy observes: `Obstacles` or `Perception`.
        let observed = out
            .obstacles
            .as_ref()
            .and_then(|o| (o as &dyn Any).downcast_ref::<S::Observation>())
            .or_else(|| (&out.perception as &dyn Any).downcast_ref::<S::Observation>());
        match observed {
            Some(o) => self.node.push_observation(v, *o),
            None => Ok(()),
        }
    }

    fn drain(&mut self, v: usize, trace: &mut Trace) -> Result<Vec<Command>, String> {
        let mut commands = Vec::new();
        while let Some(out) = self.node.next_output(v).map_err(|e| e.to_string())? {
            match out.diagnostic {
                Some(Diagnostic::Avoidance(m)) => trace.push(TopicKind::Avoidance, &m),
                Some(other) => return Err(format!("no topic for diagnostic {other:?}")),
                None => {}
            }
            trace.push(self.command_kind, &out.command);
            for e in [out.mode_switch, out.fault].into_iter().flatten() {
                trace.push(TopicKind::Events, &e);
            }
            commands.push(Box::new(out.command) as Command);
        }
        Ok(commands)
    }
}

struct Build<'a>(&'a Scenario, &'a Topics);

impl StrategyVisitor for Build<'_> {
    type Output = Result<Box<dyn PlanningRole>, InProcessError>;

    fn visit<S: Strategy>(self) -> Self::Output {
        let command_kind = S::command_topic(self.1, 0).kind;
        Ok(Box::new(Planning::<S> {
            node: StrategyNode::<S>::new(self.0)?,
            command_kind,
        }))
    }
}

/// A scenario's process group in one thread (module doc).
pub struct InProcessGroup {
    sim: Sim,
    sensing: Option<SensingNode>,
    planning: Option<Box<dyn PlanningRole>>,
    control: Option<ControlNode>,
    consensus: Option<ConsensusGroup>,
    /// `swarm.proximity_range` (swarm runs).
    proximity_range: f64,
    end: RunEnd,
    /// Per vehicle, its goal region's radius.
    goal_tolerance: Vec<f64>,
    dt: f64,
    frame: u64,
    points: Vec<[f32; 3]>,
    trace: Trace,
    finished: bool,
}

impl InProcessGroup {
    /// The group of `scenario` (which should have passed `aviary check`): the roles
    /// the topic table gives it, built as their processes build them.
    pub fn new(scenario: &Scenario) -> Result<Self, InProcessError> {
        let run = RunName::new("in-process").map_err(|e| InProcessError::Step {
            frame: 0,
            detail: e.to_string(),
        })?;
        let topics = Topics::new(&run, scenario);
        let mut sim = Sim::new(scenario)?;
        let planning = match topics.publishes(Role::Planning) {
            true => Some(strategies::visit(scenario, Build(scenario, &topics))??),
            false => None,
        };
        let control = topics
            .publishes(Role::Control)
            .then(|| ControlNode::new(scenario))
            .transpose()?;
        let sensing = topics
            .publishes(Role::Sensing)
            .then(|| SensingNode::new(scenario))
            .transpose()?;
        let consensus = scenario
            .is_swarm()
            .then(|| ConsensusGroup::new(scenario))
            .transpose()?;
        let end = RunEnd::new(
            sim.schedule.final_frame,
            RunEnd::settle_frames(scenario.sim.settle_s, scenario.sim.physics_hz),
        );
        let mut trace = Trace::default();
        trace_events(&mut trace, &start_contacts(&mut sim.vehicles, &sim.world));
        Ok(InProcessGroup {
            goal_tolerance: (0..sim.vehicles.len())
                .map(|v| scenario.goal_tolerance(v))
                .collect(),
            sensing,
            sim,
            planning,
            control,
            consensus,
            proximity_range: scenario.proximity_range(),
            end,
            dt: scenario.dt(),
            frame: 0,
            points: Vec::with_capacity(scenario.max_cloud_points()),
            trace,
            finished: false,
        })
    }

    /// The sim (its vehicles' exact states, the world).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The next frame to run.
    pub fn frame(&self) -> u64 {
        self.frame
    }

    /// The messages so far.
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// Runs frame k (module doc); `false` once k is the final frame (then nothing is
    /// published and the group stays there).
    pub fn step(&mut self) -> Result<bool, InProcessError> {
        let frame = self.frame;
        let all_at_goal = self
            .sim
            .vehicles
            .iter()
            .all(|v| v.goal_reached_at.is_some());
        if self.finished || self.end.is_final(frame, all_at_goal) {
            self.finished = true;
            self.trace.final_frame = frame;
            return Ok(false);
        }
        let fail = |detail: String| InProcessError::Step { frame, detail };
        if self.sim.schedule.publishes_at(frame) {
            self.publish_and_answer(frame)?;
        }
        self.integrate().map_err(fail)?;
        self.frame += 1;
        let stamp = self.sim.schedule.stamp_ns(self.frame);
        let found = after_step(
            &mut self.sim.vehicles,
            &self.sim.world,
            &mut self.sim.contacts,
            self.frame,
            stamp,
            &|v| self.goal_tolerance.get(v).copied().unwrap_or(0.0),
        );
        if found.goal_reached {
            self.end.goal_reached(self.frame);
        }
        trace_events(&mut self.trace, &found.events);
        match found.non_finite {
            Some(e) => Err(fail(e.to_string())),
            None => Ok(true),
        }
    }

    /// Runs to the final frame; the trace of the whole run.
    pub fn run(mut self) -> Result<Trace, InProcessError> {
        while self.step()? {}
        Ok(self.trace)
    }

    /// The states and clouds due at `frame`, and every role's answer to them.
    fn publish_and_answer(&mut self, frame: u64) -> Result<(), InProcessError> {
        let schedule = &self.sim.schedule;
        let stamp = schedule.stamp_ns(frame);
        if let Some(group) = self.consensus.as_mut() {
            if !Schedule::due(schedule.state_period, frame) {
                return Ok(());
            }
            return swarm_frame(
                group,
                &mut self.sim.vehicles,
                &mut self.trace,
                self.proximity_range,
                frame,
                stamp,
            );
        }
        let (Some(sensing), Some(planning)) = (self.sensing.as_mut(), self.planning.as_mut())
        else {
            return Ok(());
        };
        let mut states = Vec::new();
        if Schedule::due(schedule.state_period, frame) {
            for v in &self.sim.vehicles {
                let s = v.state_message(frame, stamp);
                self.trace.push(TopicKind::State, &s);
                states.push(s);
            }
        }
        for (i, s) in states.iter().enumerate() {
            sensing.push_state(i, *s)?;
            planning.push_state(i, *s)?;
            if let Some(c) = self.control.as_mut() {
                c.push_state(i, *s)?;
            }
        }
        for v in self.sim.vehicles.iter_mut() {
            let i = v.index as usize;
            let mut commands = Vec::new();
            if Schedule::due(schedule.camera_period(i), frame) {
                self.points.clear();
                v.capture(&self.sim.world, &mut self.points);
                let pose = v.pose();
                let (width, height, range_max) = cloud_shape(&v.sensors);
                let cloud = CloudHeader {
                    header: Header::new(v.index, frame, stamp, frame_id::SENSOR),
                    sensor_position: pose.translation.vector.into(),
                    sensor_attitude: quat_to_array(&pose.rotation),
                    width,
                    height,
                    range_max,
                };
                let out = sensing.process(i, &cloud, &self.points)?;
                if let Some(o) = &out.obstacles {
                    self.trace.push(TopicKind::Obstacles, o);
                }
                self.trace.push(TopicKind::Perception, &out.perception);
                planning.push_sensing(i, &out)?;
            }
            let fail = |detail: String| InProcessError::Step { frame, detail };
            for cmd in planning.drain(i, &mut self.trace).map_err(fail)? {
                match (
                    self.control.as_mut(),
                    cmd.downcast_ref::<TrajectoryReference>(),
                ) {
                    (Some(c), Some(r)) => c.push_reference(i, *r)?,
                    _ => commands.push(cmd),
                }
            }
            if let Some(c) = self.control.as_mut() {
                while let Some(cmd) = c.next_output(i)? {
                    self.trace.push(TopicKind::Command, &cmd);
                    commands.push(Box::new(cmd));
                }
            }
            // The sim keeps the newest command of the frame.
            if let Some(cmd) = commands.last() {
                v.apply_command(cmd.as_ref())
                    .map_err(|e| fail(format!("rejected command of vehicle {}: {e}", v.index)))?;
            }
        }
        Ok(())
    }

    fn integrate(&mut self) -> Result<(), String> {
        for v in self.sim.vehicles.iter_mut() {
            v.step(self.dt)
                .map_err(|e| format!("integrating vehicle {}: {e}", v.index))?;
        }
        Ok(())
    }
}

/// A swarm run's frame: every agent's state in one slice, every consensus process's
/// answer to it, and each agent's command applied.
fn swarm_frame(
    group: &mut ConsensusGroup,
    vehicles: &mut [SimVehicle],
    trace: &mut Trace,
    proximity_range: f64,
    frame: u64,
    stamp: u64,
) -> Result<(), InProcessError> {
    let n = vehicles.len() as u32;
    let header = SwarmHeader::part(Header::new(RUN_LEVEL, frame, stamp, 0), 0, n, n);
    let states: Vec<AgentState> = vehicles
        .iter()
        .map(|v| v.agent_state(proximity_range))
        .collect();
    trace.push_parts(TopicKind::SwarmState, &[(header, states.clone())]);
    let step = group.on_states(&header, &states)?;
    trace.push_parts(TopicKind::Beacon, &step.beacons);
    trace.push_parts(TopicKind::Flocking, &step.records);
    trace.push_parts(TopicKind::Acceleration, &step.commands);
    for (h, commands) in &step.commands {
        for (k, c) in commands.iter().enumerate() {
            let agent = h.first as usize + k;
            let v = vehicles.get_mut(agent).ok_or(InProcessError::Step {
                frame,
                detail: format!("a command for agent {agent} of {n}"),
            })?;
            v.apply_command(c).map_err(|e| InProcessError::Step {
                frame,
                detail: format!("rejected command of agent {agent}: {e}"),
            })?;
        }
    }
    Ok(())
}

fn trace_events(trace: &mut Trace, events: &[VehicleEvent]) {
    for e in events {
        trace.push::<Event>(TopicKind::Events, &e.event);
    }
}
