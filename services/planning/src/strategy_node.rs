//! The planning role of a scenario for any [`Strategy`], with no IPC: per vehicle it
//! joins the state of each planning frame k (the trigger) with the strategy's
//! observation of the last camera frame ≤ k ([`StepJoin`]) and steps the vehicle's
//! strategy. The process (`main.rs`) and re-simulation run the same code, so the same
//! inputs give the same outputs, bit for bit.
//!
//! Cadence: a step runs exactly at the planning frames (`Schedule::due(planning_period,
//! k)`) and waits until the observation of `last_due(camera_period, k)` has arrived —
//! what the sim's lockstep also waits for before it integrates frame k.

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{Header, Stamped, State};
use aviary_interfaces::scenario::{Scenario, ScenarioError};
use aviary_interfaces::schedule::{Schedule, StepJoin, UnknownVehicle, VehicleJoins};

use crate::strategy::{Strategy, StrategyInput, StrategyOutput};

/// Why [`StrategyNode::next_output`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum StrategyStepError<E: std::error::Error + 'static> {
    /// See [`UnknownVehicle`].
    #[error(transparent)]
    UnknownVehicle(#[from] UnknownVehicle),
    /// The vehicle's strategy failed.
    #[error("vehicle {vehicle}: {source}")]
    Strategy {
        /// Vehicle index.
        vehicle: usize,
        /// What the strategy said.
        source: E,
    },
}

/// A scenario's planning role for strategy `S` (module doc).
#[derive(Debug, Clone)]
pub struct StrategyNode<S: Strategy> {
    config: S::Config,
    strategies: Vec<S>,
    goals: Vec<Vec3>,
    joins: VehicleJoins<State, S::Observation>,
    /// Planning step [s]: planning period × frame length.
    dt: f64,
}

impl<S: Strategy> StrategyNode<S> {
    /// The node of `scenario`: its `[strategy]` must be of kind `S::KIND` and pass every
    /// check of the registry ([`crate::strategies::config`]).
    pub fn new(scenario: &Scenario) -> Result<Self, ScenarioError> {
        let config = crate::strategies::config::<S>(scenario)?;
        let schedule = Schedule::new(scenario);
        let n = scenario.vehicles.len();
        Ok(StrategyNode {
            strategies: (0..n).map(|v| S::new(&config, scenario, v)).collect(),
            config,
            goals: scenario
                .vehicles
                .iter()
                .map(|v| Vec3::from(v.goal))
                .collect(),
            joins: VehicleJoins::new(n, |v| {
                StepJoin::new(schedule.planning_period, schedule.camera_period(v))
            }),
            dt: schedule.planning_period as f64 * scenario.dt(),
        })
    }

    /// The validated `[strategy]` table.
    pub fn config(&self) -> &S::Config {
        &self.config
    }

    /// Vehicle `v`'s strategy (its state), if `v` exists.
    pub fn strategy(&self, v: usize) -> Option<&S> {
        self.strategies.get(v)
    }

    /// Number of vehicles.
    pub fn vehicles(&self) -> usize {
        self.joins.len()
    }

    /// Planning step [s].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// A state of vehicle `v` (in frame order); only planning frames trigger a step.
    pub fn push_state(&mut self, v: usize, state: State) -> Result<(), UnknownVehicle> {
        self.joins.push_trigger(v, state.header.frame, state)
    }

    /// An observation of vehicle `v` (in frame order).
    pub fn push_observation(
        &mut self,
        v: usize,
        observation: S::Observation,
    ) -> Result<(), UnknownVehicle> {
        let frame = observation.header().frame;
        self.joins.push_input(v, frame, observation)
    }

    /// Runs vehicle `v`'s next due step, if its inputs are there: `None` while the
    /// oldest pending planning frame still waits for its observation. Call until `None`.
    #[allow(clippy::type_complexity)]
    pub fn next_output(
        &mut self,
        v: usize,
    ) -> Result<Option<StrategyOutput<S::Command>>, StrategyStepError<S::Error>> {
        let Some((k, state, observation)) = self.joins.next_step(v)? else {
            return Ok(None);
        };
        let input = StrategyInput {
            header: Header::new(v as u32, k, state.header.stamp_ns, 0),
            state: &state,
            observation: &observation,
            goal: self.goals[v],
            dt: self.dt,
        };
        self.strategies[v]
            .step(&input)
            .map(Some)
            .map_err(|source| StrategyStepError::Strategy { vehicle: v, source })
    }
}
