//! Every topic name of a run, with its QoS, built in this one place. Services receive
//! typed [`Topic<T>`]s and never spell a topic string.
//!
//! Layout: `aviary/<run>/clock`, `aviary/<run>/events`, `aviary/<run>/recorder/ack`,
//! `aviary/<run>/stats`, `aviary/<run>/v<i>/{state,cloud,perception,reference,command,events}`,
//! plus the control event services `aviary/<run>/ready` and `aviary/<run>/start`.
//! The recording channel of a topic is its name without `aviary/<run>` (`/v0/state`),
//! so recordings replay into any run.

use std::marker::PhantomData;

use crate::msgs::{
    AttitudeThrust, Clock, Event, Perception, Ack, RunStats, State, TrajectoryReference,
};
use crate::scenario::Scenario;

/// A validated run namespace: 1–40 characters of `[a-z0-9_-]`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RunName(String);

/// An invalid run name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid run name `{0}`: use 1–40 characters of [a-z0-9_-]")]
pub struct RunNameError(pub String);

impl RunName {
    pub fn new(name: &str) -> Result<Self, RunNameError> {
        let ok = !name.is_empty()
            && name.len() <= 40
            && name
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_' || b == b'-');
        if ok {
            Ok(Self(name.to_string()))
        } else {
            Err(RunNameError(name.to_string()))
        }
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// iceoryx2 resource prefix of this run (`/dev/shm/<prefix>…`).
    pub fn shm_prefix(&self) -> String {
        format!("aviary_{}_", self.0)
    }

    /// iceoryx2 root path of this run (node and service directories).
    pub fn root_path(&self) -> String {
        format!("/tmp/aviary/{}/", self.0)
    }
}

impl std::fmt::Display for RunName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Quality of service of a topic, fixed by whoever creates it first; every process
/// builds it from the same scenario, so all agree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Publisher slots (1 for command topics: nobody can hijack a vehicle).
    pub max_publishers: usize,
    pub max_subscribers: usize,
    /// Samples a subscriber can hold unread (sized for the lockstep lag bound).
    pub buffer: usize,
    pub max_nodes: usize,
    /// Slice topics: the largest slice (elements); 0 for fixed-size messages.
    pub max_slice_len: usize,
}

/// What a topic carries (used by the recorder and tools).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum TopicKind {
    Clock,
    State,
    Cloud,
    Perception,
    Reference,
    Command,
    Events,
    Ack,
    Stats,
}

/// A typed topic: name, recording channel, QoS, vehicle.
#[derive(Debug, Clone)]
pub struct Topic<T> {
    pub name: String,
    pub channel: String,
    pub qos: Qos,
    pub kind: TopicKind,
    /// Vehicle index, `None` for run-level topics.
    pub vehicle: Option<u32>,
    _t: PhantomData<fn() -> T>,
}

/// Marker type of the point-cloud slice topic (`[Point]` payload + `CloudHeader`).
#[derive(Debug, Clone, Copy)]
pub struct Cloud;

/// A topic with its type erased (for listings and the recorder).
#[derive(Debug, Clone)]
pub struct AnyTopic {
    pub name: String,
    pub channel: String,
    pub kind: TopicKind,
    pub vehicle: Option<u32>,
}

impl<T> Topic<T> {
    fn new(run: &RunName, rel: String, qos: Qos, kind: TopicKind, vehicle: Option<u32>) -> Self {
        Topic {
            name: format!("aviary/{run}/{rel}"),
            channel: format!("/{rel}"),
            qos,
            kind,
            vehicle,
            _t: PhantomData,
        }
    }

    pub fn erased(&self) -> AnyTopic {
        AnyTopic {
            name: self.name.clone(),
            channel: self.channel.clone(),
            kind: self.kind,
            vehicle: self.vehicle,
        }
    }
}

/// Every topic of one run, derived from the run name and the scenario.
#[derive(Debug, Clone)]
pub struct Topics {
    pub run: RunName,
    vehicles: u32,
    max_lag: u64,
    state_period: u64,
    camera_periods: Vec<u64>,
    control_period: u64,
    planning_period: u64,
    max_cloud_points: usize,
}

const MAX_SUBSCRIBERS: usize = 16;
const MAX_NODES: usize = 32;

impl Topics {
    pub fn new(run: &RunName, scenario: &Scenario) -> Self {
        Topics {
            run: run.clone(),
            vehicles: scenario.vehicles.len() as u32,
            max_lag: scenario.lockstep.max_lag_frames,
            state_period: scenario.period_frames(scenario.rates.state_hz),
            camera_periods: scenario
                .vehicles
                .iter()
                .map(|v| scenario.period_frames(v.camera.rate_hz))
                .collect(),
            control_period: scenario.period_frames(scenario.rates.control_hz),
            planning_period: scenario.period_frames(scenario.rates.planning_hz),
            max_cloud_points: scenario.max_cloud_points(),
        }
    }

    /// Number of vehicles.
    pub fn vehicles(&self) -> u32 {
        self.vehicles
    }

    /// Subscriber buffer that holds everything a topic of this period can publish
    /// while the slowest consumer is `max_lag` frames behind, with margin.
    fn buffer_for(&self, period: u64) -> usize {
        (self.max_lag.div_ceil(period.max(1)) as usize + 4).max(8)
    }

    fn qos(&self, period: u64, publishers: usize) -> Qos {
        Qos {
            max_publishers: publishers,
            max_subscribers: MAX_SUBSCRIBERS,
            buffer: self.buffer_for(period),
            max_nodes: MAX_NODES,
            max_slice_len: 0,
        }
    }

    fn min_period(&self) -> u64 {
        let cam = self
            .camera_periods
            .iter()
            .copied()
            .min()
            .unwrap_or(u64::MAX);
        self.state_period.min(cam).max(1)
    }

    /// Run clock (published on every frame where anything is due).
    pub fn clock(&self) -> Topic<Clock> {
        Topic::new(
            &self.run,
            "clock".into(),
            self.qos(self.min_period(), 2),
            TopicKind::Clock,
            None,
        )
    }

    /// Run-level events (faults, run end).
    pub fn run_events(&self) -> Topic<Event> {
        let mut q = self.qos(1, 8);
        q.buffer = q.buffer.max(64);
        Topic::new(&self.run, "events".into(), q, TopicKind::Events, None)
    }

    /// Recorder acknowledgements.
    pub fn recorder_ack(&self) -> Topic<Ack> {
        Topic::new(
            &self.run,
            "recorder/ack".into(),
            self.qos(self.min_period(), 1),
            TopicKind::Ack,
            None,
        )
    }

    /// End-of-run statistics.
    pub fn stats(&self) -> Topic<RunStats> {
        Topic::new(
            &self.run,
            "stats".into(),
            self.qos(1000, 1),
            TopicKind::Stats,
            None,
        )
    }

    pub fn state(&self, v: u32) -> Topic<State> {
        Topic::new(
            &self.run,
            format!("v{v}/state"),
            self.qos(self.state_period, 2),
            TopicKind::State,
            Some(v),
        )
    }

    pub fn cloud(&self, v: u32) -> Topic<Cloud> {
        let period = self.camera_periods.get(v as usize).copied().unwrap_or(1);
        let mut q = self.qos(period, 2);
        q.max_subscribers = 8;
        q.max_slice_len = self.max_cloud_points;
        Topic::new(
            &self.run,
            format!("v{v}/cloud"),
            q,
            TopicKind::Cloud,
            Some(v),
        )
    }

    pub fn perception(&self, v: u32) -> Topic<Perception> {
        let period = self.camera_periods.get(v as usize).copied().unwrap_or(1);
        Topic::new(
            &self.run,
            format!("v{v}/perception"),
            self.qos(period, 2),
            TopicKind::Perception,
            Some(v),
        )
    }

    pub fn reference(&self, v: u32) -> Topic<TrajectoryReference> {
        Topic::new(
            &self.run,
            format!("v{v}/reference"),
            self.qos(self.planning_period, 1),
            TopicKind::Reference,
            Some(v),
        )
    }

    /// The vehicle's command topic: exactly one publisher slot.
    pub fn command(&self, v: u32) -> Topic<AttitudeThrust> {
        Topic::new(
            &self.run,
            format!("v{v}/command"),
            self.qos(self.control_period, 1),
            TopicKind::Command,
            Some(v),
        )
    }

    /// Per-vehicle events (mode switches, goal reached, collisions).
    pub fn vehicle_events(&self, v: u32) -> Topic<Event> {
        let mut q = self.qos(1, 8);
        q.buffer = q.buffer.max(64);
        Topic::new(
            &self.run,
            format!("v{v}/events"),
            q,
            TopicKind::Events,
            Some(v),
        )
    }

    /// Event service the processes notify once their ports exist.
    pub fn ready_event(&self) -> String {
        format!("aviary/{}/ready", self.run)
    }

    /// Event service the supervisor notifies when every process is ready.
    pub fn start_event(&self) -> String {
        format!("aviary/{}/start", self.run)
    }

    /// Every data topic of the run (what the recorder records).
    pub fn all(&self) -> Vec<AnyTopic> {
        let mut out = vec![
            self.clock().erased(),
            self.run_events().erased(),
            self.recorder_ack().erased(),
            self.stats().erased(),
        ];
        for v in 0..self.vehicles {
            out.push(self.state(v).erased());
            out.push(self.cloud(v).erased());
            out.push(self.perception(v).erased());
            out.push(self.reference(v).erased());
            out.push(self.command(v).erased());
            out.push(self.vehicle_events(v).erased());
        }
        out
    }

    /// Period (frames) of a vehicle's camera.
    pub fn camera_period(&self, v: u32) -> u64 {
        self.camera_periods.get(v as usize).copied().unwrap_or(1)
    }
}
