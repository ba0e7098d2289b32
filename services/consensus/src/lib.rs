//! The consensus role's algorithms (no IPC): the radio model that delivers beacons,
//! the agent host that keeps each agent to its own state and its delivered beacons,
//! and the multi-agent laws (thesis ch8 flocking).
//!
//! Layout, bottom up:
//!
//! * [`region_function`]: `Γ(z)` (eq. `equ:regionFunction`) and its antiderivative.
//! * [`potentials`]: the scalar errors, `U_{i,α}`, `U_{i,G}` and the forces `f_α`,
//!   `f_G`, `f_O`.
//! * [`obstacle_direction`]: the safe direction `n_iO` (a half-away vortex).
//! * [`null_space`]: the null-space priority `f̃ = f + ξ` (with the corrected `N2`).
//! * [`orientation`]: `r(Θ)`, `Θ_f` of a vector, angle wrapping, [`orientation::Dims`].
//! * [`flocking_params`]: [`FlockingParams`], the `[strategy]` table of `kind =
//!   "flocking"`, and the `k_v` condition.
//! * [`flocking_law`]: one agent's step of the bounded law eq. `equ:ch8:control`.
//! * [`mod@lyapunov`]: `V(E)` of eq. `equ:ch8:lyap` over states and law records.
//! * [`radio`]: [`RadioConfig`] (`[consensus.radio]`), [`Radio`] and [`Delivered`].
//! * [`agent_host`]: [`Agent`] and [`AgentHost`], the structural isolation of agents.

#![warn(missing_docs)]
// Units are written in brackets (`[m]`, `[m/s]`), house style; they are not links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod agent_host;
pub mod consensus_node;
pub mod flocking_law;
pub mod flocking_params;
pub mod laws;
pub mod lyapunov;
pub mod null_space;
pub mod obstacle_direction;
pub mod orientation;
pub mod potentials;
pub mod radio;
pub mod region_function;
pub mod swarm_metrics;

pub use agent_host::{Agent, AgentHost, AgentStepError, HostCreateError, HostStepError};
pub use flocking_law::{
    flocking_field, flocking_step, FlockingField, FlockingMemory, FlockingStepError,
};
pub use flocking_params::{FlockingParams, Neighbours};
pub use lyapunov::{lyapunov, LyapunovError, LyapunovTerms};
pub use null_space::{null_space_priority, NullSpacePriority};
pub use orientation::Dims;
pub use radio::{Delivered, Radio, RadioConfig, RadioPushError};

#[cfg(test)]
mod closed_loop_tests;
#[cfg(test)]
mod test_model;
