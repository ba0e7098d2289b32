//! `reactive_ch5` as a [`Strategy`]: the chapter-5 reactive trajectory generator
//! ([`step`]: rules R1/R2, pure pursuit eq. `equ:ch5:u_pp` or the avoidance law eq.
//! `equ:ch5:navigationLaw3D`, reference model eq. `equ:ch5:model3D`) for a quadrotor's
//! tracking controller.
//!
//! Reads the [`Perception`] of the last camera frame ≤ k, publishes the
//! [`TrajectoryReference`] (p_r, v_r, a_r, ψ_r) of frame k and a `MODE_SWITCH` event
//! when the mode changed; no recorded diagnostic. The planner state is created at the
//! vehicle's first planning frame, from its state there.

use aviary_interfaces::msgs::{
    event_kind, Event, Perception, TrajectoryReference, MODE_OBSTACLE_AVOIDANCE, MODE_PURE_PURSUIT,
};
use aviary_interfaces::scenario::{FieldError, Scenario, ScenarioError};
use aviary_interfaces::topics::{Topic, Topics};
use aviary_interfaces::vehicles::QUADROTOR;

use crate::ch5_params::Ch5Params;
use crate::reactive_ch5::{step, Ch5InitError, Ch5State, Mode, ObstacleObservation, PlannerInput};
use crate::strategy::{Strategy, StrategyInput, StrategyOutput};

/// `Event::source` of the planner's events.
pub const EVENT_SOURCE: &str = "planning";

/// `TrajectoryReference::mode` (and mode-switch event code) of a planner mode: the
/// law, not the chapter's M-number (`MODE_PURE_PURSUIT` = 1, `MODE_OBSTACLE_AVOIDANCE`
/// = 2).
pub fn mode_code(m: Mode) -> u32 {
    match m {
        Mode::ObstacleAvoidance => MODE_OBSTACLE_AVOIDANCE,
        _ => MODE_PURE_PURSUIT,
    }
}

/// The chapter-5 strategy of one vehicle.
#[derive(Debug, Clone)]
pub struct Ch5Strategy {
    params: Ch5Params,
    /// Created at the first step.
    planner: Option<Ch5State>,
}

impl Ch5Strategy {
    /// The planner state, once the first step has run.
    pub fn planner(&self) -> Option<&Ch5State> {
        self.planner.as_ref()
    }
}

impl Strategy for Ch5Strategy {
    const KIND: &'static str = crate::strategies::REACTIVE_CH5;
    const SUMMARY: &'static str = "thesis ch5: reactive trajectory generation (pure pursuit \
                                   with the map F, obstacle avoidance in a plane of \
                                   avoidance, rules R1/R2) for a tracking controller";
    type Config = Ch5Params;
    type Observation = Perception;
    type Command = TrajectoryReference;
    type Error = Ch5InitError;

    fn check_config(config: &Ch5Params) -> Result<(), FieldError> {
        config.check()
    }

    /// Every vehicle must be a `quadrotor` (the reference is tracked by `control`).
    fn check_scenario(_config: &Ch5Params, scenario: &Scenario) -> Result<(), ScenarioError> {
        crate::strategies::require_models(scenario, Self::KIND, QUADROTOR)
    }

    fn new(config: &Ch5Params, _scenario: &Scenario, _vehicle: usize) -> Self {
        Self {
            params: *config,
            planner: None,
        }
    }

    fn observation_topic(topics: &Topics, v: u32) -> Topic<Perception> {
        topics.perception(v)
    }

    fn command_topic(topics: &Topics, v: u32) -> Topic<TrajectoryReference> {
        topics.reference(v)
    }

    fn step(
        &mut self,
        input: &StrategyInput<'_, Perception>,
    ) -> Result<StrategyOutput<TrajectoryReference>, Ch5InitError> {
        let (s, p, goal) = (input.state, input.observation, input.goal);
        let params = &self.params;
        let planner = match &mut self.planner {
            Some(pl) => pl,
            slot => slot.insert(Ch5State::new(s.position(), s.velocity(), goal, params)?),
        };
        let obstacle = ObstacleObservation::from_perception(p);
        let out = step(
            planner,
            params,
            &PlannerInput {
                goal,
                dt: input.dt,
                obstacle,
            },
        );
        let header = input.header;
        let reference = TrajectoryReference {
            header,
            position: out.position.into(),
            velocity: out.velocity.into(),
            acceleration: out.acceleration.into(),
            yaw: out.yaw,
            yaw_rate: 0.0,
            mode: mode_code(out.mode),
            pad: 0,
        };
        let v = header.vehicle;
        let mode_switch = out.switch.map(|sw| {
            let text = format!(
                "vehicle {v}: {:?} -> {:?} ({:?}) at d = {:.3} m",
                sw.from, sw.to, sw.reason, out.distance
            );
            Event::new(
                header,
                event_kind::MODE_SWITCH,
                mode_code(sw.to),
                f64::from(mode_code(sw.from)),
                EVENT_SOURCE,
                &text,
            )
        });
        Ok(StrategyOutput {
            command: reference,
            diagnostic: None,
            mode_switch,
            fault: None,
        })
    }
}
