//! Every topic name of a run, with its QoS, built in this one place. Services receive
//! typed [`Topic<T>`]s and never spell a topic string.
//!
//! Layout: `aviary/<run>/clock`, `aviary/<run>/events`, `aviary/<run>/recorder/ack`,
//! `aviary/<run>/stats`, `aviary/<run>/v<i>/{state,cloud,perception,reference,command,events}`,
//! plus the control event services `aviary/<run>/ready` and `aviary/<run>/start`.
//! The recording channel of a topic is its name without `aviary/<run>` (`/v0/state`),
//! so recordings replay into any run.

use std::marker::PhantomData;

mod table;

pub use table::{
    Applies, Cadence, Grant, Publisher, Scope, SliceSpec, TopicKind, TopicSpec, VehicleSetup, TABLE,
};

use crate::msgs::{
    AccelerationCommand, Ack, AgentState, AttitudeThrust, AvoidanceState, Beacon, Clock,
    CloudHeader, ConsensusStats, Event, FlockingState, Obstacles, Perception, PlanarSteering,
    Point, RunStats, State, SteeringCommand, SwarmHeader, TrajectoryReference, VelocityCommand,
};
use crate::scenario::Scenario;

/// Longest time the sim goes without publishing a clock frame or a heartbeat
/// ([`Topics::heartbeat_event`]) while it is well: a quarter of the smallest
/// `lockstep.timeout_s` the supervisor judges it by is always more than this.
pub const HEARTBEAT_PERIOD: std::time::Duration = std::time::Duration::from_millis(250);

/// Where every run's directory is (`<RUN_ROOT>/<run>/`: iceoryx2's root path, the
/// effective scenario, the manifest).
pub const RUN_ROOT: &str = "/tmp/aviary";

/// Where every run's shared-memory files are (`<SHM_DIR>/aviary_<run>.…`).
pub const SHM_DIR: &str = "/dev/shm";

/// Longest run name [characters]. iceoryx2's resources of a run carry the name twice
/// (the root `/tmp/aviary/<run>/` and the prefix `aviary_<run>.` of every service file),
/// and its event sockets must fit a 108-byte Unix socket path: 25 characters still
/// start a run, 26 fail with `ResourceCreationFailed` (measured 2026-12-19); one spare.
pub const MAX_RUN_NAME: usize = 24;

/// A validated run namespace: 1–[`MAX_RUN_NAME`] characters of `[a-z0-9_-]`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RunName(String);

/// An invalid run name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid run name `{0}`: use 1–24 characters of [a-z0-9_-]")]
pub struct RunNameError(pub String);

impl RunName {
    pub fn new(name: &str) -> Result<Self, RunNameError> {
        let ok = !name.is_empty()
            && name.len() <= MAX_RUN_NAME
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

    /// iceoryx2 resource prefix of this run (`/dev/shm/<prefix>…`): `aviary_<run>.`.
    /// The `.` cannot occur in a run name, so no run's prefix is the start of another
    /// run's files (with `_`, run `a`'s prefix was a prefix of run `a_b`'s files).
    pub fn shm_prefix(&self) -> String {
        format!("aviary_{}.", self.0)
    }

    /// The run a shared-memory file name belongs to, if it is an Aviary run's.
    pub fn of_shm_file(file: &str) -> Option<RunName> {
        let (name, _) = file.strip_prefix("aviary_")?.split_once('.')?;
        RunName::new(name).ok()
    }

    /// iceoryx2 root path of this run (node and service directories).
    pub fn root_path(&self) -> String {
        format!("{RUN_ROOT}/{}/", self.0)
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
/// form) against the [`TABLE`]. `None` if it is not one of Aviary's topics.
pub fn parse_relative(rel: &str) -> Option<RelativeTopic> {
    parse_spec(rel).map(|(spec, vehicle, process)| RelativeTopic {
        kind: spec.kind,
        vehicle,
        process,
    })
}

/// The [`TABLE`] row of a relative name, with the vehicle and process it names.
pub fn parse_spec(rel: &str) -> Option<(&'static TopicSpec, Option<u32>, Option<String>)> {
    let rel = rel.strip_prefix('/').unwrap_or(rel);
    TABLE
        .iter()
        .find_map(|spec| table::match_pattern(spec.pattern, rel).map(|(v, p)| (spec, v, p)))
}

/// Whether a custom process may be granted a topic of this kind: outputs of the
/// built-in services (handed over) and event topics (shared). The clock, vehicle state
/// and clouds belong to the sim; acknowledgements and statistics to their owners.
pub fn grantable(kind: TopicKind) -> bool {
    kind.spec().grant != Grant::No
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

/// Marker type of a slice topic: `[E]` payload with an `H` user header.
pub struct Slice<E, H>(PhantomData<fn() -> (E, H)>);

/// Marker type of the point-cloud slice topic (`[Point]` payload + `CloudHeader`).
pub type Cloud = Slice<Point, CloudHeader>;

/// A topic with its type erased (for listings and the recorder).
#[derive(Debug, Clone)]
pub struct AnyTopic {
    pub name: String,
    pub channel: String,
    pub kind: TopicKind,
    pub vehicle: Option<u32>,
    pub qos: Qos,
}

impl AnyTopic {
    /// This topic with its message type restored (pick `T` with
    /// [`with_message_type!`](crate::with_message_type)).
    pub fn typed<T>(&self) -> Topic<T> {
        Topic {
            name: self.name.clone(),
            channel: self.channel.clone(),
            qos: self.qos,
            kind: self.kind,
            vehicle: self.vehicle,
            _t: PhantomData,
        }
    }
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

    /// The name relative to the run (`v0/command`), as scenarios grant it.
    pub fn relative(&self) -> &str {
        self.channel.trim_start_matches('/')
    }

    pub fn erased(&self) -> AnyTopic {
        AnyTopic {
            name: self.name.clone(),
            channel: self.channel.clone(),
            kind: self.kind,
            vehicle: self.vehicle,
            qos: self.qos,
        }
    }
}

/// Every topic of one run, derived from the run name and the scenario.
#[derive(Debug, Clone)]
pub struct Topics {
    pub run: RunName,
    vehicles: u32,
    /// What decides each vehicle's topics ([`Applies`]).
    setups: Vec<VehicleSetup>,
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
    /// Processes of the consensus role (`[consensus] agents_per_process`).
    consensus_groups: usize,
}

const MAX_SUBSCRIBERS: usize = 16;
const MAX_NODES: usize = 32;

impl Topics {
    pub fn new(run: &RunName, scenario: &Scenario) -> Self {
        Topics {
            run: run.clone(),
            vehicles: scenario.vehicles.len() as u32,
            setups: (0..scenario.vehicles.len())
                .map(|v| scenario.vehicle_setup(v))
                .collect(),
            max_lag: scenario.lockstep.max_lag_frames,
            state_period: scenario.period_frames(scenario.rates.state_hz),
            camera_periods: (0..scenario.vehicles.len())
                .map(|v| scenario.period_frames(scenario.cloud_rate_hz(v)))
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
            consensus_groups: scenario.consensus_groups().len(),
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
        let spec = TopicKind::ProcessAck.spec();
        self.of_spec(spec, None, Some(name))
    }

    /// Number of vehicles.
    pub fn vehicles(&self) -> u32 {
        self.vehicles
    }

    /// Whether row `spec` exists for vehicle `v` (run-level rows: always; a swarm
    /// row carries the elements of the agents it applies to).
    pub fn applies(&self, spec: &TopicSpec, v: u32) -> bool {
        matches!(spec.scope, Scope::Run | Scope::Process)
            || self
                .setups
                .get(v as usize)
                .is_some_and(|s| spec.applies.holds(s))
    }

    /// Whether built-in `role` publishes some topic of this run (a run-level row, or a
    /// vehicle row that exists for some vehicle).
    pub fn publishes(&self, role: crate::roles::Role) -> bool {
        TABLE
            .iter()
            .any(|s| s.role() == Some(role) && self.exists(s))
    }

    /// Whether row `spec` has a topic in this run: run-level and process rows always,
    /// vehicle and swarm rows when they apply to some vehicle.
    pub fn exists(&self, spec: &TopicSpec) -> bool {
        matches!(spec.scope, Scope::Run | Scope::Process)
            || (0..self.vehicles).any(|v| self.applies(spec, v))
    }

    /// Processes of the consensus role (each hosts a contiguous range of agents).
    pub fn consensus_groups(&self) -> usize {
        self.consensus_groups
    }

    /// The row of `kind` that exists for vehicle `v`, if any.
    pub fn vehicle_spec(&self, kind: TopicKind, v: u32) -> Option<&'static TopicSpec> {
        TABLE
            .iter()
            .find(|s| s.kind == kind && s.scope == Scope::Vehicle && self.applies(s, v))
    }

    /// The lockstep output rows of vehicle `v` in chain order (its perception, then
    /// what its model is commanded through).
    pub fn lockstep_outputs(&self, v: u32) -> impl Iterator<Item = &'static TopicSpec> + '_ {
        TABLE
            .iter()
            .filter(move |s| s.lockstep_output && self.applies(s, v))
    }

    /// The command row of vehicle `v`: its last lockstep output (what the sim applies).
    pub fn command_spec(&self, v: u32) -> Option<&'static TopicSpec> {
        self.lockstep_outputs(v).last()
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
        let q = self.qos(self.min_period(), publishers);
        Qos {
            buffer: self.clock_buffer(),
            // Every consensus process follows the clock.
            max_subscribers: q.max_subscribers + self.consensus_groups,
            max_nodes: q.max_nodes + self.consensus_groups,
            ..q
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

    /// QoS of `spec`'s topic `rel` (of vehicle `v`), from its cadence, publishers and
    /// grants.
    fn spec_qos(&self, spec: &TopicSpec, v: Option<u32>, rel: &str) -> Qos {
        let publishers = match (spec.grant, spec.publisher) {
            (_, Publisher::Group(_)) => self.consensus_groups.max(1),
            (Grant::Shared, p) => p.builtin_slots() + self.granted(rel),
            (_, p) => p.builtin_slots(),
        };
        let period = match spec.cadence {
            Cadence::ClockFrames => return self.clock_qos(publishers),
            Cadence::State => self.state_period,
            Cadence::Camera => self.camera_period(v.unwrap_or(0)),
            Cadence::Planning => self.planning_period,
            Cadence::Control => self.control_period,
            Cadence::Sporadic => 1,
            Cadence::Final => 1000,
        };
        let mut q = self.qos(period, publishers);
        if matches!(spec.scope, Scope::Run | Scope::Swarm) {
            // Every consensus process may read run-level and swarm topics (the clock,
            // the states, the beacons).
            q.max_subscribers += self.consensus_groups;
            q.max_nodes += self.consensus_groups;
        }
        if spec.cadence == Cadence::Sporadic {
            q.buffer = q.buffer.max(64);
        }
        if spec.scope == Scope::Swarm {
            // One part per publisher per frame: the buffer holds every part of the
            // frames a consumer may lag.
            q.buffer *= publishers.max(1);
            q.max_slice_len = self.vehicles.max(1) as usize;
        } else if spec.slice.is_some() {
            q.max_subscribers = 8;
            q.max_slice_len = self.max_cloud_points;
        }
        q
    }

    /// The topic of table row `spec` for vehicle `v` / process `name`.
    pub fn of_spec<T>(&self, spec: &TopicSpec, v: Option<u32>, name: Option<&str>) -> Topic<T> {
        let rel = table::fill_pattern(spec.pattern, v, name);
        let qos = self.spec_qos(spec, v, &rel);
        let vehicle = (spec.scope == Scope::Vehicle).then(|| v.unwrap_or(0));
        Topic::new(&self.run, rel, qos, spec.kind, vehicle)
    }

    /// The topic of the row of `kind` in `scope` (run or vehicle level).
    fn of_kind<T>(&self, kind: TopicKind, v: Option<u32>) -> Topic<T> {
        let scope = if v.is_some() {
            Scope::Vehicle
        } else {
            Scope::Run
        };
        let spec = TABLE
            .iter()
            .find(|s| s.kind == kind && (s.scope == scope || s.scope == Scope::Swarm))
            .unwrap_or(kind.spec());
        self.of_spec(spec, v, None)
    }

    /// Run clock (published on every frame where anything is due).
    pub fn clock(&self) -> Topic<Clock> {
        self.of_kind(TopicKind::Clock, None)
    }

    /// Run-level events (faults, run end).
    pub fn run_events(&self) -> Topic<Event> {
        self.of_kind(TopicKind::Events, None)
    }

    /// Recorder acknowledgements.
    pub fn recorder_ack(&self) -> Topic<Ack> {
        self.of_kind(TopicKind::RecorderAck, None)
    }

    /// End-of-run statistics.
    pub fn stats(&self) -> Topic<RunStats> {
        self.of_kind(TopicKind::Stats, None)
    }

    pub fn state(&self, v: u32) -> Topic<State> {
        self.of_kind(TopicKind::State, Some(v))
    }

    pub fn cloud(&self, v: u32) -> Topic<Cloud> {
        self.of_kind(TopicKind::Cloud, Some(v))
    }

    pub fn perception(&self, v: u32) -> Topic<Perception> {
        self.of_kind(TopicKind::Perception, Some(v))
    }

    pub fn reference(&self, v: u32) -> Topic<TrajectoryReference> {
        self.of_kind(TopicKind::Reference, Some(v))
    }

    /// The vehicle's command topic: exactly one publisher slot (the built-in control,
    /// or the custom process granted it, which then replaces control for this vehicle;
    /// perception and reference are handed over the same way).
    pub fn command(&self, v: u32) -> Topic<AttitudeThrust> {
        self.of_kind(TopicKind::Command, Some(v))
    }

    /// `(V, u)` of a `nonholonomic3d` vehicle.
    pub fn steering(&self, v: u32) -> Topic<SteeringCommand> {
        self.of_kind(TopicKind::Steering, Some(v))
    }

    /// `(V, u)` of a `unicycle` vehicle.
    pub fn planar_steering(&self, v: u32) -> Topic<PlanarSteering> {
        self.of_kind(TopicKind::PlanarSteering, Some(v))
    }

    /// `u` of an `integrator` vehicle.
    pub fn velocity(&self, v: u32) -> Topic<VelocityCommand> {
        self.of_kind(TopicKind::Velocity, Some(v))
    }

    /// Fitted ellipsoids (`ellipsoids` perception pipeline).
    pub fn obstacles(&self, v: u32) -> Topic<Obstacles> {
        self.of_kind(TopicKind::Obstacles, Some(v))
    }

    /// The ch4 law's state per planning step.
    pub fn avoidance(&self, v: u32) -> Topic<AvoidanceState> {
        self.of_kind(TopicKind::Avoidance, Some(v))
    }

    /// Every agent's state (`swarm/state`).
    pub fn swarm_state(&self) -> Topic<Slice<AgentState, SwarmHeader>> {
        self.of_kind(TopicKind::SwarmState, None)
    }

    /// Every agent's beacon as sent (`swarm/beacon`).
    pub fn beacons(&self) -> Topic<Slice<Beacon, SwarmHeader>> {
        self.of_kind(TopicKind::Beacon, None)
    }

    /// `(a, α)` of every `nonholonomic_accel` agent (`swarm/acceleration`).
    pub fn accelerations(&self) -> Topic<Slice<AccelerationCommand, SwarmHeader>> {
        self.of_kind(TopicKind::Acceleration, None)
    }

    /// Each consensus process's cumulative timing (`swarm/consensus_stats`).
    pub fn consensus_stats(&self) -> Topic<ConsensusStats> {
        self.of_kind(TopicKind::ConsensusStats, None)
    }

    /// The flocking law's internals (`swarm/flocking`).
    pub fn flocking(&self) -> Topic<Slice<FlockingState, SwarmHeader>> {
        self.of_kind(TopicKind::Flocking, None)
    }

    /// Per-vehicle events (mode switches, goal reached, collisions).
    pub fn vehicle_events(&self, v: u32) -> Topic<Event> {
        self.of_kind(TopicKind::Events, Some(v))
    }

    /// Event service the processes notify once their ports exist.
    pub fn ready_event(&self) -> String {
        format!("aviary/{}/ready", self.run)
    }

    /// Event service the supervisor notifies when every process is ready.
    pub fn start_event(&self) -> String {
        format!("aviary/{}/start", self.run)
    }

    /// Event service the sim notifies while it blocks (waiting for the lockstep or
    /// pacing real time) at least every [`HEARTBEAT_PERIOD`], so the supervisor can
    /// tell a waiting sim from a hung or stopped one.
    pub fn heartbeat_event(&self) -> String {
        format!("aviary/{}/heartbeat", self.run)
    }

    /// Every data topic of the run (what the recorder records), row by row of the
    /// [`TABLE`], per vehicle only the rows that exist for it ([`Topics::applies`]).
    pub fn all(&self) -> Vec<AnyTopic> {
        let mut out = Vec::new();
        for spec in TABLE {
            match spec.scope {
                Scope::Run => out.push(self.of_spec::<()>(spec, None, None).erased()),
                Scope::Vehicle => {
                    for v in (0..self.vehicles).filter(|v| self.applies(spec, *v)) {
                        out.push(self.of_spec::<()>(spec, Some(v), None).erased());
                    }
                }
                Scope::Process => {
                    for p in &self.participants {
                        out.push(self.of_spec::<()>(spec, None, Some(p)).erased());
                    }
                }
                Scope::Swarm => {
                    if self.exists(spec) {
                        out.push(self.of_spec::<()>(spec, None, None).erased());
                    }
                }
            }
        }
        out
    }

    /// Period (frames) of a vehicle's camera.
    pub fn camera_period(&self, v: u32) -> u64 {
        self.camera_periods.get(v as usize).copied().unwrap_or(1)
    }
}

#[cfg(test)]
mod run_name_tests {
    use super::*;

    #[test]
    fn run_names_are_bounded_by_the_socket_path() {
        let longest = "a".repeat(MAX_RUN_NAME);
        assert_eq!(
            RunName::new(&longest).map(|r| r.as_str().len()),
            Ok(MAX_RUN_NAME)
        );
        let long = "a".repeat(MAX_RUN_NAME + 1);
        let err = RunName::new(&long).expect_err("too long");
        assert!(err.to_string().contains("1–24 characters"), "{err}");
        assert!(err.to_string().contains(&long));
        for bad in ["", "Upper", "a b", "a/b", "ä"] {
            assert!(RunName::new(bad).is_err(), "{bad:?}");
        }
    }
}
