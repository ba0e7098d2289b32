//! The seam between a navigation strategy and the planning role: what the role hands a
//! strategy for one vehicle at one planning frame, and what it publishes from the answer.
//! No IPC here — the process (`main.rs`) and `aviary resim` drive the same trait.
//!
//! ```text
//! per vehicle v, per planning frame k (StrategyNode joins the inputs):
//!   State of k ──┐
//!                ├─▶ Strategy::step ─▶ Command    (lockstep output of k, one publisher)
//!   Observation ─┘   (goal, dt)        Diagnostic (recorded, optional)
//!   (last camera frame ≤ k)            Events     (mode switch, fault)
//! ```
//!
//! A strategy is one type implementing [`Strategy`]: its `kind`, its `[strategy]`
//! table (serde, defaults, validation), its cross-checks against the rest of the
//! scenario, the topics it reads and commands on, and its per-vehicle step. Adding one
//! is its own files plus one line in the registry ([`crate::strategies`]).

use std::fmt::Debug;

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{AvoidanceState, Event, Header, Stamped, State};
use aviary_interfaces::scenario::{FieldError, Scenario, ScenarioError};
use aviary_interfaces::topics::{Topic, Topics};
use aviary_interfaces::zero_copy::{PlainOldDataWithoutPadding, ZeroCopySend};
use schemars::JsonSchema;
use serde::de::DeserializeOwned;

/// A message a strategy reads or publishes: a fixed-layout, stamped bus payload.
pub trait Message:
    Stamped + ZeroCopySend + PlainOldDataWithoutPadding + Copy + Debug + 'static
{
}

impl<T: Stamped + ZeroCopySend + PlainOldDataWithoutPadding + Copy + Debug + 'static> Message
    for T
{
}

/// What one step of one vehicle gets.
#[derive(Debug, Clone, Copy)]
pub struct StrategyInput<'a, O> {
    /// Header of every output of this step: the vehicle, the planning frame `k` and the
    /// sim time of its state (`seq` 0, the bus fills it; world frame).
    pub header: Header,
    /// The vehicle's state at frame `k` (from the sim: unchecked outside data).
    pub state: &'a State,
    /// The perception-side message of the vehicle's last camera frame ≤ `k` (unchecked
    /// outside data).
    pub observation: &'a O,
    /// `G` [m], world ENU: the vehicle's goal.
    pub goal: Vec3,
    /// Planning step [s]: planning period × frame length.
    pub dt: f64,
}

/// A recorded diagnostic message of a step. The process publishes each kind on its
/// topic (the topic table says for which vehicles it exists).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Diagnostic {
    /// The chapter-4 law's state (`v<i>/avoidance`).
    Avoidance(AvoidanceState),
}

/// What one step of one vehicle publishes, all stamped with the step's header.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrategyOutput<C> {
    /// The command of frame `k` (the lockstep output the sim or controller waits for).
    pub command: C,
    /// A recorded diagnostic, if the strategy has one.
    pub diagnostic: Option<Diagnostic>,
    /// A `MODE_SWITCH` event (`code` = new mode, `value` = old mode) when the mode
    /// changed at this step.
    pub mode_switch: Option<Event>,
    /// A `FAULT` event (per vehicle, not fatal) when the step started to refuse its
    /// inputs (published once per episode, not at every step).
    pub fault: Option<Event>,
}

/// One navigation strategy, per vehicle (module doc).
pub trait Strategy: Sized + 'static {
    /// `[strategy] kind`.
    const KIND: &'static str;
    /// One line for `aviary check --list` and the schema.
    const SUMMARY: &'static str;

    /// The `[strategy]` table without `kind` (`deny_unknown_fields`, thesis names,
    /// defaults).
    type Config: DeserializeOwned + JsonSchema + Debug + Clone;
    /// The perception-side message joined to each planning frame (camera cadence).
    type Observation: Message;
    /// The command published at every planning frame.
    type Command: Message;
    /// Why a step failed (a non-recoverable input; bad numbers are handled in the step).
    type Error: std::error::Error + Clone + PartialEq + Send + Sync + 'static;

    /// Validates the table; the error names the field under its scenario key.
    fn check_config(config: &Self::Config) -> Result<(), FieldError>;

    /// Checks what the strategy needs from the rest of the scenario (vehicle models,
    /// perception pipeline, rates), given its checked table; errors name the field and
    /// its line.
    fn check_scenario(config: &Self::Config, scenario: &Scenario) -> Result<(), ScenarioError>;

    /// The strategy of vehicle `vehicle` (the config has passed
    /// [`Strategy::check_config`]).
    fn new(config: &Self::Config, scenario: &Scenario, vehicle: usize) -> Self;

    /// The topic of [`Strategy::Observation`] for vehicle `v`.
    fn observation_topic(topics: &Topics, v: u32) -> Topic<Self::Observation>;

    /// The topic of [`Strategy::Command`] for vehicle `v`.
    fn command_topic(topics: &Topics, v: u32) -> Topic<Self::Command>;

    /// One planning step of this vehicle.
    fn step(
        &mut self,
        input: &StrategyInput<'_, Self::Observation>,
    ) -> Result<StrategyOutput<Self::Command>, Self::Error>;
}
