//! Which recorded channels feed which service and which carry the outputs a resim
//! compares, read off the topic table (the channel's row and vehicle), never off the
//! channel's name:
//!
//! | service  | fed (inputs)                          | compared (outputs)                              |
//! |----------|---------------------------------------|-------------------------------------------------|
//! | planning | `/v<i>/state`, `/v<i>/perception`     | `/v<i>/reference`, mode switches on `/v<i>/events` |
//! | control  | `/v<i>/state`, `/v<i>/reference`      | `/v<i>/command`                                 |
//!
//! Every other channel (clouds, the clock, run-level topics, …) is ignored.

use aviary_interfaces::msgs::{Perception, State, TrajectoryReference};
use aviary_interfaces::schema::MessageSchema;
use aviary_interfaces::topics::{Scope, TopicKind, TopicSpec, TABLE};

use super::ResimService;

/// An output topic a resim compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[non_exhaustive]
pub enum OutputTopic {
    /// `/v<i>/reference` (planning).
    Reference,
    /// `MODE_SWITCH` events from planning on `/v<i>/events`.
    ModeSwitch,
    /// `/v<i>/command` (control).
    Command,
}

impl OutputTopic {
    /// The topic-table kind of its channel.
    pub fn kind(self) -> TopicKind {
        match self {
            OutputTopic::Reference => TopicKind::Reference,
            OutputTopic::ModeSwitch => TopicKind::Events,
            OutputTopic::Command => TopicKind::Command,
        }
    }

    /// Recording channel of vehicle `v`.
    pub fn channel(self, v: u32) -> String {
        vehicle_channel(self.kind(), v)
    }

    /// Channel plus what of it is compared (for the report).
    pub fn label(self, v: u32) -> String {
        match self {
            OutputTopic::ModeSwitch => format!("{} (planning mode switches)", self.channel(v)),
            t => t.channel(v),
        }
    }

    /// Schema of the compared message.
    pub(super) fn schema(self) -> &'static MessageSchema {
        self.kind().schema()
    }
}

/// The output topics of `service`; the first is the one that every step publishes.
pub(super) fn output_topics(service: ResimService) -> &'static [OutputTopic] {
    match service {
        ResimService::Planning => &[OutputTopic::Reference, OutputTopic::ModeSwitch],
        ResimService::Control => &[OutputTopic::Command],
    }
}

/// A recorded input topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum InputTopic {
    State,
    Perception,
    Reference,
}

/// A recorded input, in the order it is fed.
#[derive(Debug, Clone, Copy)]
pub(super) enum Input {
    State(State),
    Perception(Perception),
    Reference(TrajectoryReference),
}

impl Input {
    /// The topic-table kind of its channel (its causal rank within a frame).
    pub(super) fn kind(&self) -> TopicKind {
        match self {
            Input::State(_) => TopicKind::State,
            Input::Perception(_) => TopicKind::Perception,
            Input::Reference(_) => TopicKind::Reference,
        }
    }
}

/// What a channel is to a resim.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Role {
    Input(InputTopic),
    Output(OutputTopic),
    Ignored,
}

/// What a channel on table row `spec` is to a resim of `service`: only per-vehicle
/// topics feed a node or carry its outputs.
pub(super) fn role_of(service: ResimService, spec: &TopicSpec) -> Role {
    use ResimService::{Control, Planning};
    use TopicKind as K;
    if spec.scope != Scope::Vehicle {
        return Role::Ignored;
    }
    match (service, spec.kind) {
        (_, K::State) => Role::Input(InputTopic::State),
        (Planning, K::Perception) => Role::Input(InputTopic::Perception),
        (Planning, K::Reference) => Role::Output(OutputTopic::Reference),
        (Planning, K::Events) => Role::Output(OutputTopic::ModeSwitch),
        (Control, K::Reference) => Role::Input(InputTopic::Reference),
        (Control, K::Command) => Role::Output(OutputTopic::Command),
        _ => Role::Ignored,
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
    use aviary_interfaces::topics::parse_spec;

    #[test]
    fn every_role_is_a_per_vehicle_row_and_its_channel_parses_back() {
        for service in [ResimService::Planning, ResimService::Control] {
            let mut inputs = Vec::new();
            for spec in TABLE {
                let role = role_of(service, spec);
                if spec.scope != Scope::Vehicle {
                    assert_eq!(role, Role::Ignored, "{service} {:?}", spec.pattern);
                    continue;
                }
                if let Role::Input(t) = role {
                    inputs.push(t);
                }
                let channel = vehicle_channel(spec.kind, 3);
                let (parsed, v, _) = parse_spec(&channel).expect("a table topic");
                assert_eq!(
                    (parsed.kind, parsed.scope, v),
                    (spec.kind, Scope::Vehicle, Some(3))
                );
            }
            // Both nodes step on the state; each has one other input.
            assert_eq!(inputs.len(), 2, "{service}: {inputs:?}");
            assert!(inputs.contains(&InputTopic::State));
            for t in output_topics(service) {
                let spec = TABLE
                    .iter()
                    .find(|s| s.kind == t.kind() && s.scope == Scope::Vehicle)
                    .expect("a per-vehicle row");
                assert_eq!(role_of(service, spec), Role::Output(*t));
                assert_eq!(t.schema().type_name, spec.type_name());
            }
        }
        assert_eq!(OutputTopic::Command.channel(0), "/v0/command");
        assert_eq!(
            OutputTopic::ModeSwitch.label(2),
            "/v2/events (planning mode switches)"
        );
    }

    #[test]
    fn inputs_rank_in_the_causal_order_of_a_frame() {
        let rank = |i: Input| crate::recording::frame_order(i.kind());
        let s = rank(Input::State(State::default()));
        let p = rank(Input::Perception(Perception::default()));
        let r = rank(Input::Reference(TrajectoryReference::default()));
        assert!(s < p && p < r, "state {s}, perception {p}, reference {r}");
    }
}
