//! The vocabulary of a resim: the recorded messages it feeds a node ([`Input`], of an
//! [`InputTopic`]) and the outputs it compares ([`OutputTopic`]), each named by its
//! topic-table kind, never by a channel name. Which of them a given resim reads is its
//! [`Wiring`](super::wiring::Wiring). A swarm topic's output is one element of its
//! slice, keyed by the agent it is for, as a per-vehicle output is keyed by its vehicle.

use std::any::Any;

use aviary_interfaces::msgs::{Obstacles, Perception, State, TrajectoryReference};
use aviary_interfaces::schema::MessageSchema;
use aviary_interfaces::topics::{Scope, TopicKind, TABLE};

/// An output topic a resim compares.
///
/// The message topics are every per-vehicle row the planning and control roles publish
/// and every swarm row the consensus role publishes (in table order); the planning
/// role's events on `/v<i>/events` are split by kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum OutputTopic {
    /// `/v<i>/reference` (planning, `reactive_ch5`).
    Reference,
    /// `/v<i>/avoidance` (planning, `reactive_ch4`'s recorded diagnostic).
    Avoidance,
    /// `/v<i>/command` (control).
    Command,
    /// `/v<i>/steering` (planning, `nonholonomic3d` vehicles).
    Steering,
    /// `/v<i>/planar_steering` (planning, `unicycle` vehicles).
    PlanarSteering,
    /// `/v<i>/velocity` (planning, `integrator` vehicles).
    Velocity,
    /// `MODE_SWITCH` events from planning on `/v<i>/events`.
    ModeSwitch,
    /// `FAULT` events from planning on `/v<i>/events`.
    Fault,
    /// One agent's element of `swarm/beacon` (consensus).
    Beacon,
    /// One agent's element of `swarm/flocking` (consensus, the ch8 law's record).
    Flocking,
    /// One agent's element of `swarm/acceleration` (consensus).
    Acceleration,
}

impl OutputTopic {
    /// The output topic of a message row of `kind`, if a resim compares it.
    pub fn of_kind(kind: TopicKind) -> Option<OutputTopic> {
        Some(match kind {
            TopicKind::Reference => OutputTopic::Reference,
            TopicKind::Avoidance => OutputTopic::Avoidance,
            TopicKind::Command => OutputTopic::Command,
            TopicKind::Steering => OutputTopic::Steering,
            TopicKind::PlanarSteering => OutputTopic::PlanarSteering,
            TopicKind::Velocity => OutputTopic::Velocity,
            TopicKind::Beacon => OutputTopic::Beacon,
            TopicKind::Flocking => OutputTopic::Flocking,
            TopicKind::Acceleration => OutputTopic::Acceleration,
            _ => return None,
        })
    }

    /// The topic-table kind of its channel.
    pub fn kind(self) -> TopicKind {
        match self {
            OutputTopic::Reference => TopicKind::Reference,
            OutputTopic::Avoidance => TopicKind::Avoidance,
            OutputTopic::Command => TopicKind::Command,
            OutputTopic::Steering => TopicKind::Steering,
            OutputTopic::PlanarSteering => TopicKind::PlanarSteering,
            OutputTopic::Velocity => TopicKind::Velocity,
            OutputTopic::ModeSwitch | OutputTopic::Fault => TopicKind::Events,
            OutputTopic::Beacon => TopicKind::Beacon,
            OutputTopic::Flocking => TopicKind::Flocking,
            OutputTopic::Acceleration => TopicKind::Acceleration,
        }
    }

    /// A swarm topic: one slice per frame, an output per agent.
    pub fn is_swarm(self) -> bool {
        self.kind().spec().scope == Scope::Swarm
    }

    /// Recording channel of vehicle `v` (a swarm topic's one channel serves every agent).
    pub fn channel(self, v: u32) -> String {
        match self.is_swarm() {
            true => format!("/{}", self.kind().spec().pattern),
            false => vehicle_channel(self.kind(), v),
        }
    }

    /// Channel plus what of it is compared (for the report).
    pub fn label(self, v: u32) -> String {
        match self {
            OutputTopic::ModeSwitch => format!("{} (planning mode switches)", self.channel(v)),
            OutputTopic::Fault => format!("{} (planning faults)", self.channel(v)),
            t if t.is_swarm() => format!("{} (agent {v})", t.channel(v)),
            t => t.channel(v),
        }
    }

    /// Who output `v` of this topic is for: `vehicle 2` or, on a swarm topic, `agent 2`.
    pub fn subject(self, v: u32) -> String {
        match self.is_swarm() {
            true => format!("agent {v}"),
            false => format!("vehicle {v}"),
        }
    }

    /// Schema of the compared message (a swarm topic's element).
    pub(super) fn schema(self) -> &'static MessageSchema {
        self.kind().schema()
    }
}

/// A recorded input topic (a message type a resim can feed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum InputTopic {
    State,
    Perception,
    Obstacles,
    Reference,
}

impl InputTopic {
    /// The input topic of a row of `kind`, if a resim can feed its messages.
    pub(super) fn of_kind(kind: TopicKind) -> Option<InputTopic> {
        Some(match kind {
            TopicKind::State => InputTopic::State,
            TopicKind::Perception => InputTopic::Perception,
            TopicKind::Obstacles => InputTopic::Obstacles,
            TopicKind::Reference => InputTopic::Reference,
            _ => return None,
        })
    }
}

/// A recorded input, in the order it is fed.
#[derive(Debug, Clone)]
pub(super) enum Input {
    State(State),
    Perception(Perception),
    /// Boxed: over 1.5 kB (16 ellipsoids), several times any other input.
    Obstacles(Box<Obstacles>),
    Reference(TrajectoryReference),
}

impl Input {
    /// The topic-table kind of its channel (its causal rank within a frame).
    pub(super) fn kind(&self) -> TopicKind {
        match self {
            Input::State(_) => TopicKind::State,
            Input::Perception(_) => TopicKind::Perception,
            Input::Obstacles(_) => TopicKind::Obstacles,
            Input::Reference(_) => TopicKind::Reference,
        }
    }

    /// The message, for a node generic over its input type to take as its own
    /// (`downcast_ref::<S::Observation>()`).
    pub(super) fn message(&self) -> &dyn Any {
        match self {
            Input::State(m) => m,
            Input::Perception(m) => m,
            Input::Obstacles(m) => &**m,
            Input::Reference(m) => m,
        }
    }
}

/// Recording channel of vehicle `v`'s topic of `kind` (`/v0/state`): the table's
/// per-vehicle row of `kind`, its pattern filled.
pub(super) fn vehicle_channel(kind: TopicKind, v: u32) -> String {
    let spec = TABLE
        .iter()
        .find(|s| s.kind == kind && s.scope == Scope::Vehicle)
        .unwrap_or(kind.spec());
    format!("/{}", spec.pattern.replace("{v}", &v.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::roles::Role;
    use aviary_interfaces::topics::parse_spec;

    #[test]
    fn every_output_row_of_planning_and_control_is_an_output_topic() {
        for spec in TABLE.iter().filter(|s| s.scope == Scope::Vehicle) {
            let published = matches!(spec.role(), Some(Role::Planning | Role::Control));
            match OutputTopic::of_kind(spec.kind) {
                Some(t) => {
                    assert!(published, "{:?} is not a service output", spec.kind);
                    assert_eq!(t.kind(), spec.kind);
                    assert_eq!(t.schema().type_name, spec.type_name());
                    let (parsed, v, _) = parse_spec(&t.channel(3)).expect("a table topic");
                    assert_eq!((parsed.kind, v), (spec.kind, Some(3)));
                }
                None => assert!(!published, "{:?} has no OutputTopic", spec.kind),
            }
        }
        assert_eq!(OutputTopic::Command.channel(0), "/v0/command");
        assert_eq!(
            OutputTopic::ModeSwitch.label(2),
            "/v2/events (planning mode switches)"
        );
        assert_eq!(OutputTopic::Fault.label(0), "/v0/events (planning faults)");
    }

    #[test]
    fn every_swarm_row_of_consensus_with_elements_is_an_output_topic() {
        for spec in TABLE.iter().filter(|s| s.scope == Scope::Swarm) {
            let output = spec.role() == Some(Role::Consensus) && spec.slice.is_some();
            match OutputTopic::of_kind(spec.kind) {
                Some(t) => {
                    assert!(output, "{:?} is not a consensus slice", spec.kind);
                    assert!(t.is_swarm());
                    assert_eq!(t.schema().type_name, spec.type_name());
                    assert_eq!(t.channel(7), format!("/{}", spec.pattern));
                }
                None => assert!(!output, "{:?} has no OutputTopic", spec.kind),
            }
        }
        assert_eq!(
            OutputTopic::Acceleration.label(12),
            "/swarm/acceleration (agent 12)"
        );
        assert_eq!(OutputTopic::Acceleration.subject(12), "agent 12");
        assert_eq!(OutputTopic::Command.subject(1), "vehicle 1");
        assert!(!OutputTopic::Command.is_swarm());
    }

    #[test]
    fn inputs_rank_in_the_causal_order_of_a_frame() {
        let rank = |i: Input| crate::recording::frame_order(i.kind());
        let s = rank(Input::State(State::default()));
        let o = rank(Input::Obstacles(Box::default()));
        let p = rank(Input::Perception(Perception::default()));
        let r = rank(Input::Reference(TrajectoryReference::default()));
        assert!(
            s < o && o < p && p < r,
            "state {s}, obstacles {o}, perception {p}, reference {r}"
        );
        assert_eq!(
            InputTopic::of_kind(TopicKind::Obstacles),
            Some(InputTopic::Obstacles)
        );
        assert!(Input::Obstacles(Box::default())
            .message()
            .downcast_ref::<Obstacles>()
            .is_some());
    }
}
