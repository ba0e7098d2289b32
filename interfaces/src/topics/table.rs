//! The one table of a run's topics: name pattern, message type, publisher, schedule,
//! grants and lockstep role. Topic names and QoS ([`super::Topics`]), relative-name
//! parsing, the recorder's channels, replay, resim, `topic list` and the sim's lockstep
//! progress all derive from it.
//!
//! Adding a message and its topic is the message's file plus one [`TABLE`] row (and
//! its arm in [`with_message_type!`](crate::with_message_type), next to the row).
//! A row's position is the causal order of the messages of one frame, which is also
//! the chain order in which late outputs are blamed.

use crate::msgs::{
    AccelerationCommand, Ack, AgentState, AttitudeThrust, AvoidanceState, Beacon, Clock,
    CloudHeader, ConsensusStats, Event, FlockingState, Obstacles, Perception, PlanarSteering,
    Point, RunStats, State, SteeringCommand, SwarmHeader, TrajectoryReference, VelocityCommand,
};
use crate::roles::Role;
use crate::schema::{fnv1a64, MessageSchema, Schema};

/// What a topic carries: the identity of a [`TABLE`] row. Exhaustive on purpose:
/// [`with_message_type!`](crate::with_message_type) must cover every kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TopicKind {
    Clock,
    State,
    Cloud,
    Perception,
    Reference,
    /// Attitude + thrust of a quadrotor (from control).
    Command,
    /// `(V, u)` of a `nonholonomic3d` vehicle (from planning).
    Steering,
    /// `(V, u)` of a `unicycle` vehicle (from planning).
    PlanarSteering,
    /// `u` of an `integrator` vehicle (from planning).
    Velocity,
    /// Fitted ellipsoids of the `ellipsoids` perception pipeline.
    Obstacles,
    /// The ch4 law's plane of avoidance and mode, per planning step.
    Avoidance,
    Events,
    RecorderAck,
    Stats,
    /// A custom lockstep participant's acknowledgements (`proc/<name>/ack`).
    ProcessAck,
    /// Every agent's state (`swarm/state`, a slice of `AgentState`).
    SwarmState,
    /// Every agent's radio beacon (`swarm/beacon`, a slice of `Beacon`).
    Beacon,
    /// `(a, α)` of every `nonholonomic_accel` agent (`swarm/acceleration`).
    Acceleration,
    /// The ch8 flocking law's internals per agent and step (`swarm/flocking`).
    Flocking,
    /// Each consensus process's cumulative timing (`swarm/consensus_stats`).
    ConsensusStats,
}

/// Whose topic it is: per run, per vehicle or per custom process.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// `clock`, `events`, …: one per run.
    Run,
    /// `v{v}/…`: one per vehicle.
    Vehicle,
    /// `proc/{name}/…`: one per custom lockstep participant.
    Process,
    /// `swarm/…`: one per run, every agent's element in one slice per frame (each
    /// publisher of a group role sends the part of the agents it hosts; readers join
    /// the parts, see `msgs::SwarmHeader`). The row's `applies` is decided per agent.
    Swarm,
}

/// When a topic carries a message, in frames of the lockstep schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cadence {
    /// On every frame the sim publishes a clock (the union of the state and camera
    /// schedules), and the final frame.
    ClockFrames,
    /// Every state period.
    State,
    /// Every period of the vehicle's camera.
    Camera,
    /// Every planning period.
    Planning,
    /// Every control period.
    Control,
    /// Whenever something happens (mode switches, faults): no schedule.
    Sporadic,
    /// Once, at the final frame.
    Final,
}

/// Whether a custom process may be granted a topic (`[[process]] publish`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grant {
    /// Never: the sim's, the recorder's or a participant's own.
    No,
    /// Handed over: the built-in publisher stops publishing it for that vehicle, and
    /// the lockstep waits for (and blames) the granted process; one owner at most.
    HandOver,
    /// Shared with the built-in publishers.
    Shared,
}

/// For which vehicles a per-vehicle row exists: the topics of a vehicle follow from its
/// model, the run's perception pipeline and its strategy (a kinematic vehicle has no
/// reference and no attitude command; only the `ellipsoids` pipeline publishes
/// obstacles). Run-level rows always exist. The kinds are the registry keys of the
/// sim (`[vehicles.model] kind`), sensing (`[sensing] kind`) and planning
/// (`[strategy] kind`); their tests check that each one named here is registered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Applies {
    Always,
    /// Vehicles of this model kind.
    Model(&'static str),
    /// Runs with this perception pipeline.
    Sensing(&'static str),
    /// Runs with this strategy.
    Strategy(&'static str),
    /// Agents of a swarm run (whose strategy the consensus role serves): they have
    /// the `swarm/…` rows instead of per-vehicle state, cloud and perception.
    Swarm,
    /// Vehicles that are not swarm agents.
    NotSwarm,
}

/// What decides a vehicle's topics (see [`Applies`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VehicleSetup {
    /// `[vehicles.model] kind`.
    pub model: String,
    /// `[sensing] kind`.
    pub sensing: String,
    /// `[strategy] kind`.
    pub strategy: String,
    /// Its strategy is served by the consensus role (a swarm agent).
    pub swarm: bool,
}

impl Applies {
    /// Whether the row exists for a vehicle set up as `v`.
    pub fn holds(self, v: &VehicleSetup) -> bool {
        match self {
            Applies::Always => true,
            Applies::Model(m) => v.model == m,
            Applies::Sensing(k) => v.sensing == k,
            Applies::Strategy(k) => v.strategy == k,
            Applies::Swarm => v.swarm,
            Applies::NotSwarm => !v.swarm,
        }
    }
}

/// Who publishes a topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Publisher {
    /// A built-in role; `Shared` topics also admit their grants.
    Role(Role),
    /// Built-in roles that share the topic (events: sim and planning, or sim and
    /// recorder), plus grants.
    Roles(&'static [Role]),
    /// The custom participant whose topic it is.
    Participant,
    /// Every process of a built-in role that runs as a group of processes (the
    /// consensus role: one publisher slot per process of the group).
    Group(Role),
}

impl Publisher {
    /// Built-in publisher slots.
    pub fn builtin_slots(self) -> usize {
        match self {
            Publisher::Role(_) | Publisher::Participant | Publisher::Group(_) => 1,
            Publisher::Roles(r) => r.len(),
        }
    }
}

/// What makes a row a slice topic: its user header and the names of its recorded
/// message (ros2msg: the header's fields, then `Element[] field`).
#[derive(Debug, Clone, Copy)]
pub struct SliceSpec {
    /// Schema of the user header.
    pub header: fn() -> &'static MessageSchema,
    /// ros2msg name of the recorded message (`aviary_msgs/msg/PointCloud`).
    pub message: &'static str,
    /// Name of the element array field (`points`).
    pub field: &'static str,
    /// Comment of the array field in the schema text.
    pub comment: &'static str,
}

/// One row of the topic table.
#[derive(Debug, Clone, Copy)]
pub struct TopicSpec {
    pub kind: TopicKind,
    /// Name relative to the run: `{v}` is the vehicle index, `{name}` a process name.
    pub pattern: &'static str,
    pub scope: Scope,
    /// Schema of the payload (of one element for slice topics).
    pub schema: fn() -> &'static MessageSchema,
    /// A slice topic's header and message names (`None`: a fixed-size message).
    pub slice: Option<SliceSpec>,
    pub publisher: Publisher,
    pub cadence: Cadence,
    pub grant: Grant,
    /// For which vehicles it exists (per-vehicle rows).
    pub applies: Applies,
    /// An output the sim waits for before it integrates a frame (and blames its
    /// publisher for when late), in chain order.
    pub lockstep_output: bool,
    /// Written to the run's recording (acknowledgements are not: they are the
    /// recorder's and the participants' own bookkeeping).
    pub recorded: bool,
    /// What it is, for `topic list` and the docs.
    pub summary: &'static str,
}

impl TopicSpec {
    /// iceoryx2 payload type name (the element type for slice topics).
    pub fn type_name(&self) -> &'static str {
        (self.schema)().type_name
    }

    /// Layout hash a recording's channel of this row must carry.
    pub fn layout_hash(&self) -> u64 {
        match self.slice {
            None => (self.schema)().layout_hash(),
            Some(slice) => fnv1a64(
                format!(
                    "{}|[{}]",
                    (slice.header)().canonical(),
                    (self.schema)().canonical()
                )
                .as_bytes(),
            ),
        }
    }

    /// The role that publishes this output for a vehicle unless it is granted away.
    pub fn role(&self) -> Option<Role> {
        match self.publisher {
            Publisher::Role(r) | Publisher::Group(r) => Some(r),
            _ => None,
        }
    }
}

/// Every topic of a run, in the causal order of one frame's messages.
pub const TABLE: &[TopicSpec] = &[
    TopicSpec {
        kind: TopicKind::Clock,
        pattern: "clock",
        scope: Scope::Run,
        schema: Clock::schema,
        slice: None,
        publisher: Publisher::Role(Role::Sim),
        cadence: Cadence::ClockFrames,
        grant: Grant::No,
        applies: Applies::Always,
        recorded: true,
        lockstep_output: false,
        summary: "lockstep clock; `CLOCK_FINAL` on the last frame",
    },
    TopicSpec {
        kind: TopicKind::State,
        pattern: "v{v}/state",
        scope: Scope::Vehicle,
        schema: State::schema,
        slice: None,
        publisher: Publisher::Role(Role::Sim),
        cadence: Cadence::State,
        grant: Grant::No,
        applies: Applies::NotSwarm,
        recorded: true,
        lockstep_output: false,
        summary: "ground-truth vehicle state",
    },
    TopicSpec {
        kind: TopicKind::Cloud,
        pattern: "v{v}/cloud",
        scope: Scope::Vehicle,
        schema: Point::schema,
        slice: Some(SliceSpec {
            header: CloudHeader::schema,
            message: "aviary_msgs/msg/PointCloud",
            field: "points",
            comment: "[m], sensor frame",
        }),
        publisher: Publisher::Role(Role::Sim),
        cadence: Cadence::Camera,
        grant: Grant::No,
        applies: Applies::NotSwarm,
        recorded: true,
        lockstep_output: false,
        summary: "sensor points (sensor frame) with the sensor pose",
    },
    TopicSpec {
        kind: TopicKind::Obstacles,
        pattern: "v{v}/obstacles",
        scope: Scope::Vehicle,
        schema: Obstacles::schema,
        slice: None,
        publisher: Publisher::Role(Role::Sensing),
        cadence: Cadence::Camera,
        grant: Grant::No,
        applies: Applies::Sensing("ellipsoids"),
        recorded: true,
        lockstep_output: false,
        summary: "fitted obstacle ellipsoids, T_i and the heading test (ch4 sensing)",
    },
    TopicSpec {
        kind: TopicKind::Perception,
        pattern: "v{v}/perception",
        scope: Scope::Vehicle,
        schema: Perception::schema,
        slice: None,
        publisher: Publisher::Role(Role::Sensing),
        cadence: Cadence::Camera,
        grant: Grant::HandOver,
        applies: Applies::NotSwarm,
        recorded: true,
        lockstep_output: true,
        summary: "nearest obstacle, d, ḋ and the safe direction",
    },
    TopicSpec {
        kind: TopicKind::Reference,
        pattern: "v{v}/reference",
        scope: Scope::Vehicle,
        schema: TrajectoryReference::schema,
        slice: None,
        publisher: Publisher::Role(Role::Planning),
        cadence: Cadence::Planning,
        grant: Grant::HandOver,
        applies: Applies::Model("quadrotor"),
        recorded: true,
        lockstep_output: true,
        summary: "trajectory reference p_r, v_r, a_r, ψ_r for the tracking controller",
    },
    TopicSpec {
        kind: TopicKind::Avoidance,
        pattern: "v{v}/avoidance",
        scope: Scope::Vehicle,
        schema: AvoidanceState::schema,
        slice: None,
        publisher: Publisher::Role(Role::Planning),
        cadence: Cadence::Planning,
        grant: Grant::No,
        applies: Applies::Strategy("reactive_ch4"),
        recorded: true,
        lockstep_output: false,
        summary: "the ch4 law per step: mode, plane of avoidance n_Pav, i_n, Γ, (V, u)",
    },
    TopicSpec {
        kind: TopicKind::Command,
        pattern: "v{v}/command",
        scope: Scope::Vehicle,
        schema: AttitudeThrust::schema,
        slice: None,
        publisher: Publisher::Role(Role::Control),
        cadence: Cadence::Control,
        grant: Grant::HandOver,
        applies: Applies::Model("quadrotor"),
        recorded: true,
        lockstep_output: true,
        summary: "attitude + thrust setpoint to a quadrotor (one publisher)",
    },
    TopicSpec {
        kind: TopicKind::Steering,
        pattern: "v{v}/steering",
        scope: Scope::Vehicle,
        schema: SteeringCommand::schema,
        slice: None,
        publisher: Publisher::Role(Role::Planning),
        cadence: Cadence::Planning,
        grant: Grant::HandOver,
        applies: Applies::Model("nonholonomic3d"),
        recorded: true,
        lockstep_output: true,
        summary: "(V, u) to a nonholonomic3d vehicle (one publisher)",
    },
    TopicSpec {
        kind: TopicKind::PlanarSteering,
        pattern: "v{v}/planar_steering",
        scope: Scope::Vehicle,
        schema: PlanarSteering::schema,
        slice: None,
        publisher: Publisher::Role(Role::Planning),
        cadence: Cadence::Planning,
        grant: Grant::HandOver,
        applies: Applies::Model("unicycle"),
        recorded: true,
        lockstep_output: true,
        summary: "(V, u) to a unicycle vehicle (one publisher)",
    },
    TopicSpec {
        kind: TopicKind::Velocity,
        pattern: "v{v}/velocity",
        scope: Scope::Vehicle,
        schema: VelocityCommand::schema,
        slice: None,
        publisher: Publisher::Role(Role::Planning),
        cadence: Cadence::Planning,
        grant: Grant::HandOver,
        applies: Applies::Model("integrator"),
        recorded: true,
        lockstep_output: true,
        summary: "velocity u to an integrator vehicle (one publisher)",
    },
    TopicSpec {
        kind: TopicKind::SwarmState,
        pattern: "swarm/state",
        scope: Scope::Swarm,
        schema: AgentState::schema,
        slice: Some(SliceSpec {
            header: SwarmHeader::schema,
            message: "aviary_msgs/msg/SwarmState",
            field: "agents",
            comment: "one per agent of the part, by vehicle index",
        }),
        publisher: Publisher::Role(Role::Sim),
        cadence: Cadence::State,
        grant: Grant::No,
        applies: Applies::Swarm,
        recorded: true,
        lockstep_output: false,
        summary: "every agent's ground-truth state (its own navigation data), one slice",
    },
    TopicSpec {
        kind: TopicKind::Beacon,
        pattern: "swarm/beacon",
        scope: Scope::Swarm,
        schema: Beacon::schema,
        slice: Some(SliceSpec {
            header: SwarmHeader::schema,
            message: "aviary_msgs/msg/SwarmBeacons",
            field: "beacons",
            comment: "one per agent of the part, by vehicle index",
        }),
        publisher: Publisher::Group(Role::Consensus),
        cadence: Cadence::Planning,
        grant: Grant::No,
        applies: Applies::Swarm,
        recorded: true,
        lockstep_output: false,
        summary: "every agent's radio beacon (as sent; the radio model decides delivery)",
    },
    TopicSpec {
        kind: TopicKind::Flocking,
        pattern: "swarm/flocking",
        scope: Scope::Swarm,
        schema: FlockingState::schema,
        slice: Some(SliceSpec {
            header: SwarmHeader::schema,
            message: "aviary_msgs/msg/SwarmFlocking",
            field: "agents",
            comment: "one per agent of the part, by vehicle index",
        }),
        publisher: Publisher::Group(Role::Consensus),
        cadence: Cadence::Planning,
        grant: Grant::No,
        applies: Applies::Strategy("flocking"),
        recorded: true,
        lockstep_output: false,
        summary: "the ch8 law per agent and step: U_i, f̃, f_α, f_G, f_O, ‖ξ‖, Θ_f and rates",
    },
    TopicSpec {
        kind: TopicKind::ConsensusStats,
        pattern: "swarm/consensus_stats",
        scope: Scope::Swarm,
        schema: ConsensusStats::schema,
        slice: None,
        publisher: Publisher::Group(Role::Consensus),
        cadence: Cadence::Planning,
        grant: Grant::No,
        applies: Applies::Swarm,
        recorded: true,
        lockstep_output: false,
        summary: "each consensus process's cumulative time: beacons, fan-out, law, publish",
    },
    TopicSpec {
        kind: TopicKind::Acceleration,
        pattern: "swarm/acceleration",
        scope: Scope::Swarm,
        schema: AccelerationCommand::schema,
        slice: Some(SliceSpec {
            header: SwarmHeader::schema,
            message: "aviary_msgs/msg/SwarmAcceleration",
            field: "commands",
            comment: "one per agent of the part, by vehicle index",
        }),
        publisher: Publisher::Group(Role::Consensus),
        cadence: Cadence::Planning,
        grant: Grant::No,
        applies: Applies::Model("nonholonomic_accel"),
        recorded: true,
        lockstep_output: true,
        summary: "(a, α) to every nonholonomic_accel agent (one slot per consensus process)",
    },
    TopicSpec {
        kind: TopicKind::Events,
        pattern: "v{v}/events",
        scope: Scope::Vehicle,
        schema: Event::schema,
        slice: None,
        publisher: Publisher::Roles(&[Role::Sim, Role::Planning]),
        cadence: Cadence::Sporadic,
        grant: Grant::Shared,
        applies: Applies::NotSwarm,
        recorded: true,
        lockstep_output: false,
        summary: "mode switches, goal reached, collisions",
    },
    TopicSpec {
        kind: TopicKind::Events,
        pattern: "events",
        scope: Scope::Run,
        schema: Event::schema,
        slice: None,
        publisher: Publisher::Roles(&[Role::Sim, Role::Recorder]),
        cadence: Cadence::Sporadic,
        grant: Grant::Shared,
        applies: Applies::Always,
        recorded: true,
        lockstep_output: false,
        summary: "run-level events: faults, run end",
    },
    TopicSpec {
        kind: TopicKind::Stats,
        pattern: "stats",
        scope: Scope::Run,
        schema: RunStats::schema,
        slice: None,
        publisher: Publisher::Role(Role::Sim),
        cadence: Cadence::Final,
        grant: Grant::No,
        applies: Applies::Always,
        recorded: true,
        lockstep_output: false,
        summary: "end-of-run statistics of the sim",
    },
    TopicSpec {
        kind: TopicKind::RecorderAck,
        pattern: "recorder/ack",
        scope: Scope::Run,
        schema: Ack::schema,
        slice: None,
        publisher: Publisher::Role(Role::Recorder),
        cadence: Cadence::ClockFrames,
        grant: Grant::No,
        applies: Applies::Always,
        recorded: false,
        lockstep_output: false,
        summary: "the recorder's acknowledgement of every clock frame",
    },
    TopicSpec {
        kind: TopicKind::ProcessAck,
        pattern: "proc/{name}/ack",
        scope: Scope::Process,
        schema: Ack::schema,
        slice: None,
        publisher: Publisher::Participant,
        cadence: Cadence::ClockFrames,
        grant: Grant::No,
        applies: Applies::Always,
        recorded: false,
        lockstep_output: false,
        summary: "a custom lockstep participant's acknowledgement of every clock frame",
    },
];

/// Calls `$body` with `$T` bound to the message type of a fixed-size topic kind, or
/// evaluates `$slice` for the slice (cloud) topic: the one place that maps a
/// [`TopicKind`] to its Rust type, for type-generic code (recorder, replay, resim).
#[macro_export]
macro_rules! with_message_type {
    ($kind:expr, $T:ident => $body:expr, slice $E:ident, $H:ident => $slice:expr) => {{
        use $crate::topics::TopicKind as K;
        match $kind {
            K::Clock => {
                type $T = $crate::msgs::Clock;
                $body
            }
            K::State => {
                type $T = $crate::msgs::State;
                $body
            }
            K::Perception => {
                type $T = $crate::msgs::Perception;
                $body
            }
            K::Reference => {
                type $T = $crate::msgs::TrajectoryReference;
                $body
            }
            K::Command => {
                type $T = $crate::msgs::AttitudeThrust;
                $body
            }
            K::Steering => {
                type $T = $crate::msgs::SteeringCommand;
                $body
            }
            K::PlanarSteering => {
                type $T = $crate::msgs::PlanarSteering;
                $body
            }
            K::Velocity => {
                type $T = $crate::msgs::VelocityCommand;
                $body
            }
            K::Obstacles => {
                type $T = $crate::msgs::Obstacles;
                $body
            }
            K::Avoidance => {
                type $T = $crate::msgs::AvoidanceState;
                $body
            }
            K::Events => {
                type $T = $crate::msgs::Event;
                $body
            }
            K::Stats => {
                type $T = $crate::msgs::RunStats;
                $body
            }
            K::ConsensusStats => {
                type $T = $crate::msgs::ConsensusStats;
                $body
            }
            K::RecorderAck | K::ProcessAck => {
                type $T = $crate::msgs::Ack;
                $body
            }
            K::Cloud => {
                #[allow(dead_code)]
                type $E = $crate::msgs::Point;
                #[allow(dead_code)]
                type $H = $crate::msgs::CloudHeader;
                $slice
            }
            K::SwarmState => {
                #[allow(dead_code)]
                type $E = $crate::msgs::AgentState;
                #[allow(dead_code)]
                type $H = $crate::msgs::SwarmHeader;
                $slice
            }
            K::Beacon => {
                #[allow(dead_code)]
                type $E = $crate::msgs::Beacon;
                #[allow(dead_code)]
                type $H = $crate::msgs::SwarmHeader;
                $slice
            }
            K::Acceleration => {
                #[allow(dead_code)]
                type $E = $crate::msgs::AccelerationCommand;
                #[allow(dead_code)]
                type $H = $crate::msgs::SwarmHeader;
                $slice
            }
            K::Flocking => {
                #[allow(dead_code)]
                type $E = $crate::msgs::FlockingState;
                #[allow(dead_code)]
                type $H = $crate::msgs::SwarmHeader;
                $slice
            }
        }
    }};
}

impl TopicKind {
    /// The table row of this kind (for `Events`, the per-vehicle row; both carry
    /// the same message).
    pub fn spec(self) -> &'static TopicSpec {
        TABLE.iter().find(|s| s.kind == self).unwrap_or(&TABLE[0])
    }

    /// Short name (`perception`, `command`): the last segment of its pattern.
    pub fn name(self) -> &'static str {
        let p = self.spec().pattern;
        p.rsplit('/').next().unwrap_or(p)
    }

    /// Schema of one message (of one element, for clouds).
    pub fn schema(self) -> &'static MessageSchema {
        (self.spec().schema)()
    }

    /// iceoryx2 payload type name of this kind's topics (the element type for clouds).
    pub fn type_name(self) -> &'static str {
        self.schema().type_name
    }
}

/// Matches a relative name against a row's pattern: the vehicle index and process
/// name it binds.
pub(crate) fn match_pattern(pattern: &str, rel: &str) -> Option<(Option<u32>, Option<String>)> {
    let mut vehicle = None;
    let mut process = None;
    let mut p = pattern.split('/');
    let mut r = rel.split('/');
    loop {
        match (p.next(), r.next()) {
            (None, None) => return Some((vehicle, process)),
            (Some("v{v}"), Some(seg)) => {
                let digits = seg.strip_prefix('v')?;
                if digits.is_empty()
                    || digits.len() > 6
                    || !digits.bytes().all(|b| b.is_ascii_digit())
                {
                    return None;
                }
                vehicle = Some(digits.parse().ok()?);
            }
            (Some("{name}"), Some(seg)) => {
                if seg.is_empty() {
                    return None;
                }
                process = Some(seg.to_string());
            }
            (Some(lit), Some(seg)) if lit == seg => {}
            _ => return None,
        }
    }
}

/// A row's name for vehicle `v` / process `name`.
pub(crate) fn fill_pattern(pattern: &str, v: Option<u32>, name: Option<&str>) -> String {
    let mut out = pattern.to_string();
    if let Some(v) = v {
        out = out.replace("{v}", &v.to_string());
    }
    if let Some(n) = name {
        out = out.replace("{name}", n);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_fill_and_match_back() {
        for spec in TABLE {
            let (v, name) = match spec.scope {
                Scope::Run | Scope::Swarm => (None, None),
                Scope::Vehicle => (Some(12), None),
                Scope::Process => (None, Some("geofence")),
            };
            let rel = fill_pattern(spec.pattern, v, name);
            assert!(!rel.contains('{'), "{rel}");
            assert_eq!(
                match_pattern(spec.pattern, &rel),
                Some((v, name.map(str::to_string))),
                "{rel}"
            );
        }
        assert_eq!(fill_pattern("v{v}/state", Some(3), None), "v3/state");
        assert_eq!(match_pattern("v{v}/state", "v3x/state"), None);
        assert_eq!(match_pattern("v{v}/state", "v3/state/x"), None);
    }

    #[test]
    fn every_kind_has_a_row_and_its_type() {
        for spec in TABLE {
            let size = crate::with_message_type!(spec.kind, T => std::mem::size_of::<T>(), slice E, H => std::mem::size_of::<E>());
            assert_eq!(size, (spec.schema)().size, "{:?}", spec.kind);
            assert_eq!(spec.kind.spec().kind, spec.kind);
        }
    }
}
