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
    Ack, AttitudeThrust, Clock, Event, Perception, RunStats, State, TrajectoryReference,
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

    /// The effective scenario of a live run (written by `aviary run` / `aviary replay`,
    /// read by every process of the run).
    pub fn scenario_path(&self) -> std::path::PathBuf {
        std::path::Path::new(&self.root_path()).join("scenario.toml")
    }

    /// The manifest of a live run (who started it, its pid).
    pub fn manifest_path(&self) -> std::path::PathBuf {
        std::path::Path::new(&self.root_path()).join("run.toml")
    }
}

impl std::fmt::Display for RunName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Quality of service of a topic, fixed by whoever creates it first; every process
/// builds it from the same scenario, so all agree. Publisher slots are exactly the
/// built-in publishers plus the scenario's grants: any other process attached to the
/// run is read-only (its publisher is refused with `BusError::PublisherSlotTaken`).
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
    RecorderAck,
    Stats,
    /// A custom lockstep participant's acknowledgements (`proc/<name>/ack`).
    ProcessAck,
}

impl TopicKind {
    /// Schema of one message (of one element, for clouds).
    pub fn schema(self) -> &'static crate::schema::MessageSchema {
        use crate::schema::Schema;
        match self {
            TopicKind::Clock => Clock::schema(),
            TopicKind::State => State::schema(),
            TopicKind::Cloud => crate::msgs::Point::schema(),
            TopicKind::Perception => Perception::schema(),
            TopicKind::Reference => TrajectoryReference::schema(),
            TopicKind::Command => AttitudeThrust::schema(),
            TopicKind::Events => Event::schema(),
            TopicKind::RecorderAck | TopicKind::ProcessAck => Ack::schema(),
            TopicKind::Stats => RunStats::schema(),
        }
    }

    /// iceoryx2 payload type name of this kind's topics (the element type for clouds).
    pub fn type_name(self) -> &'static str {
        self.schema().type_name
    }
}

/// A topic name relative to its run (`v0/state`, `clock`, `proc/geofence/ack`),
/// parsed: what it carries and for which vehicle.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RelativeTopic {
    pub kind: TopicKind,
    pub vehicle: Option<u32>,
    /// The process of a `proc/<name>/ack` topic.
    pub process: Option<String>,
}

/// Parses a relative topic name (also accepts a leading `/`, the recording channel
/// form). `None` if it is not one of Aviary's topics.
pub fn parse_relative(rel: &str) -> Option<RelativeTopic> {
    let rel = rel.strip_prefix('/').unwrap_or(rel);
    let plain = |kind| {
        Some(RelativeTopic {
            kind,
            vehicle: None,
            process: None,
        })
    };
    match rel {
        "clock" => return plain(TopicKind::Clock),
        "events" => return plain(TopicKind::Events),
        "recorder/ack" => return plain(TopicKind::RecorderAck),
        "stats" => return plain(TopicKind::Stats),
        _ => {}
    }
    let (head, tail) = rel.split_once('/')?;
    if head == "proc" {
        let name = tail.strip_suffix("/ack")?;
        return (!name.is_empty() && !name.contains('/')).then(|| RelativeTopic {
            kind: TopicKind::ProcessAck,
            vehicle: None,
            process: Some(name.to_string()),
        });
    }
    let digits = head.strip_prefix('v')?;
    if digits.is_empty() || digits.len() > 6 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let vehicle: u32 = digits.parse().ok()?;
    let kind = match tail {
        "state" => TopicKind::State,
        "cloud" => TopicKind::Cloud,
        "perception" => TopicKind::Perception,
        "reference" => TopicKind::Reference,
        "command" => TopicKind::Command,
        "events" => TopicKind::Events,
        _ => return None,
    };
    Some(RelativeTopic {
        kind,
        vehicle: Some(vehicle),
        process: None,
    })
}

/// Whether a custom process may be granted a topic of this kind: outputs of the
/// built-in services (handed over) and event topics (shared). The clock, vehicle state
/// and clouds belong to the sim; acknowledgements and statistics to their owners.
pub fn grantable(kind: TopicKind) -> bool {
    matches!(
        kind,
        TopicKind::Perception | TopicKind::Reference | TopicKind::Command | TopicKind::Events
    )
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
    /// Publish grants of custom processes: (relative topic, count).
    grants: Vec<(String, usize)>,
    /// Names of the custom lockstep participants.
    participants: Vec<String>,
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
            grants: scenario
                .processes
                .iter()
                .flat_map(|p| p.publish.iter())
                .map(|t| (t.clone(), scenario.grants(t)))
                .collect(),
            participants: scenario
                .processes
                .iter()
                .filter(|p| p.lockstep)
                .map(|p| p.name.clone())
                .collect(),
        }
    }

    /// Extra publisher slots granted on relative topic `rel`.
    fn granted(&self, rel: &str) -> usize {
        self.grants
            .iter()
            .find(|(t, _)| t == rel)
            .map(|(_, n)| *n)
            .unwrap_or(0)
    }

    /// Names of the custom lockstep participants.
    pub fn participants(&self) -> &[String] {
        &self.participants
    }

    /// The acknowledgement topic of custom process `name` (a lockstep participant).
    pub fn process_ack(&self, name: &str) -> Topic<Ack> {
        Topic::new(
            &self.run,
            format!("proc/{name}/ack"),
            self.clock_qos(1),
            TopicKind::ProcessAck,
            None,
        )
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

    /// Subscriber buffer of the topics that carry one message per clock frame (the
    /// clock and the acknowledgements). A clock goes out on every frame where the
    /// state or any camera is due, the union of their schedules, and the sim waits for
    /// the last clock at or before k − `max_lag`, so the unacknowledged clocks span at
    /// most `max_lag` + the shortest period frames: up to one per period of each
    /// distinct schedule in that window, with margin.
    fn clock_buffer(&self) -> usize {
        let window = self.max_lag + self.min_period() + 1;
        let mut periods: Vec<u64> = std::iter::once(self.state_period)
            .chain(self.camera_periods.iter().copied())
            .map(|p| p.max(1))
            .collect();
        periods.sort_unstable();
        periods.dedup();
        let clocks: u64 = periods.iter().map(|p| window.div_ceil(*p)).sum();
        (clocks as usize + 4).max(8)
    }

    /// [`Topics::qos`] of a topic with one message per clock frame.
    fn clock_qos(&self, publishers: usize) -> Qos {
        Qos {
            buffer: self.clock_buffer(),
            ..self.qos(self.min_period(), publishers)
        }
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
            self.clock_qos(1),
            TopicKind::Clock,
            None,
        )
    }

    /// Run-level events (faults, run end).
    pub fn run_events(&self) -> Topic<Event> {
        let mut q = self.qos(1, 2 + self.granted("events"));
        q.buffer = q.buffer.max(64);
        Topic::new(&self.run, "events".into(), q, TopicKind::Events, None)
    }

    /// Recorder acknowledgements.
    pub fn recorder_ack(&self) -> Topic<Ack> {
        Topic::new(
            &self.run,
            "recorder/ack".into(),
            self.clock_qos(1),
            TopicKind::RecorderAck,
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
            self.qos(self.state_period, 1),
            TopicKind::State,
            Some(v),
        )
    }

    pub fn cloud(&self, v: u32) -> Topic<Cloud> {
        let period = self.camera_periods.get(v as usize).copied().unwrap_or(1);
        let mut q = self.qos(period, 1);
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
            self.qos(period, 1),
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

    /// The vehicle's command topic: exactly one publisher slot (the built-in control,
    /// or the custom process granted it, which then replaces control for this vehicle;
    /// perception and reference are handed over the same way).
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
        let mut q = self.qos(1, 2 + self.granted(&format!("v{v}/events")));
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
        for p in &self.participants {
            out.push(self.process_ack(p).erased());
        }
        out
    }

    /// Period (frames) of a vehicle's camera.
    pub fn camera_period(&self, v: u32) -> u64 {
        self.camera_periods.get(v as usize).copied().unwrap_or(1)
    }
}
