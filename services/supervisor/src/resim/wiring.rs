//! Which recorded channels a resim feeds its node and which carry the outputs it
//! compares, read off the topic table (the channel's row and vehicle) and, for
//! planning, the scenario's strategy (its observation and command topics), never off a
//! channel's name:
//!
//! | service  | fed (inputs)                     | compared (outputs)                   |
//! |----------|----------------------------------|--------------------------------------|
//! | planning | `/v<i>/state`, S's observation   | S's command, the other planning rows |
//! |          |                                  | of the run, planning's mode switches |
//! |          |                                  | and faults on `/v<i>/events`         |
//! | control  | `/v<i>/state`, `/v<i>/reference` | `/v<i>/command`                      |
//!
//! | strategy `S`   | observation        | command           | other planning rows |
//! |----------------|--------------------|-------------------|---------------------|
//! | `reactive_ch5` | `/v<i>/perception` | `/v<i>/reference` | —                   |
//! | `reactive_ch4` | `/v<i>/obstacles`  | `/v<i>/steering`  | `/v<i>/avoidance`   |
//!
//! Every other channel (clouds, the clock, run-level topics, …) is ignored.

use aviary_interfaces::roles::Role;
use aviary_interfaces::topics::{Scope, TopicKind, TopicSpec, Topics, TABLE};

use super::inputs::{InputTopic, OutputTopic};
use super::ResimError;

/// What a resim reads from a recording and compares.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Wiring {
    /// Fed to the node: the state, then the service's other input.
    pub inputs: [InputTopic; 2],
    /// The output every step publishes (the recording's span per vehicle ends at its
    /// last one); the first of `outputs`.
    pub primary: OutputTopic,
    /// The outputs the report lists even when none exists: the primary, then the other
    /// rows the service publishes in this run, then planning's mode switches.
    /// Planning's faults are compared too, and listed only when a side has one.
    pub outputs: Vec<OutputTopic>,
    /// Planning's events on `/v<i>/events` are compared.
    pub events: bool,
}

/// What a channel is to a resim.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum ChannelRole {
    Input(InputTopic),
    Output(OutputTopic),
    /// `/v<i>/events`: its planning mode switches and faults are outputs.
    PlanningEvents,
    Ignored,
}

impl Wiring {
    /// The tracking controller: state + reference → command.
    pub fn control() -> Wiring {
        Wiring {
            inputs: [InputTopic::State, InputTopic::Reference],
            primary: OutputTopic::Command,
            outputs: vec![OutputTopic::Command],
            events: false,
        }
    }

    /// The planning role of a run with `topics` whose strategy `strategy` observes
    /// `observation` and commands on `command`: besides the command, every per-vehicle
    /// row planning publishes that exists for some vehicle of the run (the strategy's
    /// recorded diagnostics).
    pub fn planning(
        topics: &Topics,
        strategy: &str,
        observation: TopicKind,
        command: TopicKind,
    ) -> Result<Wiring, ResimError> {
        let unsupported = |what: String| ResimError::Unsupported {
            strategy: strategy.to_string(),
            what,
        };
        let observed = InputTopic::of_kind(observation)
            .filter(|t| *t != InputTopic::State)
            .ok_or_else(|| unsupported(format!("feed its observation `{observation:?}`")))?;
        let primary = OutputTopic::of_kind(command)
            .ok_or_else(|| unsupported(format!("compare its command `{command:?}`")))?;
        let mut outputs = vec![primary];
        for spec in TABLE.iter().filter(|s| {
            s.scope == Scope::Vehicle
                && s.role() == Some(Role::Planning)
                && s.kind != command
                && (0..topics.vehicles()).any(|v| topics.applies(s, v))
        }) {
            let t = OutputTopic::of_kind(spec.kind)
                .ok_or_else(|| unsupported(format!("compare `{:?}`", spec.kind)))?;
            outputs.push(t);
        }
        outputs.push(OutputTopic::ModeSwitch);
        Ok(Wiring {
            inputs: [InputTopic::State, observed],
            primary,
            outputs,
            events: true,
        })
    }

    /// What a channel on table row `spec` is to this resim: only per-vehicle topics
    /// feed a node or carry its outputs.
    pub fn role_of(&self, spec: &TopicSpec) -> ChannelRole {
        if spec.scope != Scope::Vehicle {
            return ChannelRole::Ignored;
        }
        if spec.kind == TopicKind::Events {
            return match self.events {
                true => ChannelRole::PlanningEvents,
                false => ChannelRole::Ignored,
            };
        }
        if let Some(t) = InputTopic::of_kind(spec.kind).filter(|t| self.inputs.contains(t)) {
            return ChannelRole::Input(t);
        }
        match OutputTopic::of_kind(spec.kind) {
            Some(t) if self.outputs.contains(&t) => ChannelRole::Output(t),
            _ => ChannelRole::Ignored,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::scenario::Scenario;
    use aviary_interfaces::topics::RunName;

    const DEFAULT: &str = include_str!("../../../../sim/scenarios/default.toml");
    const CH4: &str = include_str!("../../../../sim/scenarios/ch4_single_ellipsoid.toml");

    fn topics(text: &str) -> Topics {
        let sc = Scenario::from_toml_str(text, "test.toml").expect("a shipped scenario");
        Topics::new(&RunName::new("unit").expect("valid"), &sc)
    }

    /// The roles of every per-vehicle row, as (kind, role), skipping ignored rows.
    fn roles(w: &Wiring) -> Vec<(TopicKind, ChannelRole)> {
        for spec in TABLE.iter().filter(|s| s.scope != Scope::Vehicle) {
            assert_eq!(w.role_of(spec), ChannelRole::Ignored, "{:?}", spec.pattern);
        }
        TABLE
            .iter()
            .filter(|s| s.scope == Scope::Vehicle)
            .map(|s| (s.kind, w.role_of(s)))
            .filter(|(_, r)| *r != ChannelRole::Ignored)
            .collect()
    }

    #[test]
    fn ch5_planning_and_control_read_what_they_always_read() {
        use ChannelRole::*;
        let w = Wiring::planning(
            &topics(DEFAULT),
            "reactive_ch5",
            TopicKind::Perception,
            TopicKind::Reference,
        )
        .expect("supported");
        assert_eq!(
            w.outputs,
            [OutputTopic::Reference, OutputTopic::ModeSwitch],
            "no other planning row exists for a quadrotor"
        );
        assert_eq!(
            roles(&w),
            [
                (TopicKind::State, Input(InputTopic::State)),
                (TopicKind::Perception, Input(InputTopic::Perception)),
                (TopicKind::Reference, Output(OutputTopic::Reference)),
                (TopicKind::Events, PlanningEvents),
            ]
        );
        assert_eq!(
            roles(&Wiring::control()),
            [
                (TopicKind::State, Input(InputTopic::State)),
                (TopicKind::Reference, Input(InputTopic::Reference)),
                (TopicKind::Command, Output(OutputTopic::Command)),
            ]
        );
    }

    #[test]
    fn ch4_planning_reads_obstacles_and_compares_steering_and_avoidance() {
        use ChannelRole::*;
        let w = Wiring::planning(
            &topics(CH4),
            "reactive_ch4",
            TopicKind::Obstacles,
            TopicKind::Steering,
        )
        .expect("supported");
        assert_eq!(w.primary, OutputTopic::Steering);
        assert_eq!(
            w.outputs,
            [
                OutputTopic::Steering,
                OutputTopic::Avoidance,
                OutputTopic::ModeSwitch
            ]
        );
        assert_eq!(
            roles(&w),
            [
                (TopicKind::State, Input(InputTopic::State)),
                (TopicKind::Obstacles, Input(InputTopic::Obstacles)),
                (TopicKind::Avoidance, Output(OutputTopic::Avoidance)),
                (TopicKind::Steering, Output(OutputTopic::Steering)),
                (TopicKind::Events, PlanningEvents),
            ],
            "the ch4 run's /v0/perception is not read"
        );
    }

    #[test]
    fn an_observation_resim_cannot_feed_is_refused_naming_the_strategy() {
        let err = Wiring::planning(
            &topics(DEFAULT),
            "future_ch9",
            TopicKind::Cloud,
            TopicKind::Velocity,
        )
        .expect_err("clouds are not fed");
        assert_eq!(
            err.to_string(),
            "planning strategy `future_ch9`: resim cannot feed its observation `Cloud`"
        );
    }
}
