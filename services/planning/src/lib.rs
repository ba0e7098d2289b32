//! aviary-planning: the thesis's navigation strategies as pure library code (no IPC),
//! behind one [`Strategy`] seam and the `[strategy] kind` registry ([`strategies`]):
//! `reactive_ch5` (a trajectory reference for a quadrotor's controller) and
//! `reactive_ch4` (steering `(V, u)` of a nonholonomic vehicle).
//!
//! A kinematic reference model (eq. `equ:ch5:model3D`) is steered by pure pursuit
//! (mode M1, eq. `equ:ch5:u_pp`) or by the sliding-mode obstacle-avoidance law in a fixed
//! plane of avoidance (mode M2, eq. `equ:ch5:navigationLaw3D`), switched by rules R1/R2;
//! it yields `p_r`, `v_r`, `a_r`, `ψ_r` for the trajectory-tracking controller.
//!
//! The chapter-4 strategy steers the nonholonomic vehicle of eq. `equ:ch4:model3D`
//! directly: pure pursuit at `V̄` (its mode M2) or the sliding-mode law in the plane of
//! avoidance `n_Pav = T_i × a(τ)` (its mode M1, eq. `equ:ch4:navigationLaw3D`), same
//! rules R1/R2; each step yields the inputs `V`, `u` ([`reactive_ch4::step`]).
//!
//! The planning process runs every strategy through [`StrategyNode`] (joins the state
//! of each planning frame with the observation of the last camera frame, steps the
//! vehicle's [`Strategy`], builds the messages); `main.rs` picks the strategy type with
//! [`strategies::visit`] and only wires its topics.
//!
//! ```text
//! steering_map        F(w₁, w₂), f(w₁, w₂)
//! reference_model     ṗ_r = V s_r, ṡ_r = Ω, V̇ = c_v tanh(μ(V₀−V)); v_r, a_r; exact step
//! pure_pursuit        V₀, Ω_PP
//! obstacle_avoidance  χ, σ_d, plane of avoidance, Γ, Ω_OA
//! switching_rules     R1, R2, guard predicates (shared by ch. 4 and ch. 5)
//! avoidance_sign      Γ, defined by "Γ i_n points away from the obstacle" (shared)
//! plane_of_avoidance  ch. 4: n_Pav = T_i × a(τ), i_n, u = −Γ ū sgn(σ_d) i_n
//! ch4_params          Ch4Params (thesis names, ch. 4 defaults) + validation
//! reactive_ch4        Ch4State, step(): ch. 4 mode machine (M1 avoidance, M2 pursuit)
//! ch5_params          Ch5Params: the `[strategy]` table (thesis names, ch. 5 defaults,
//!                     validation)
//! strategy            the Strategy trait: per vehicle per planning frame, state +
//!                     observation in; command, diagnostic, events out
//! strategy_node       StrategyNode<S>: a scenario's planning role per frame, no IPC
//! strategies          the `[strategy] kind` registry (what `aviary check` runs, what
//!                     the process serves), cross-checks
//! reactive_ch5        Ch5State, step(): mode machine and planner step
//! ch5_strategy        Ch5Strategy: reactive_ch5 (Perception → TrajectoryReference)
//! ch4_strategy        Ch4Strategy: reactive_ch4 (Obstacles → SteeringCommand,
//!                     AvoidanceState)
//! node                PlanningNode = StrategyNode<Ch5Strategy> under resim's names
//! ```
//!
//! ```
//! use aviary_interfaces::math::Vec3;
//! use aviary_planning::{step, Ch5Params, Ch5State, PlannerInput};
//!
//! let params = Ch5Params::default();
//! let goal = Vec3::new(6.0, 0.0, 1.0);
//! let mut state = Ch5State::new(Vec3::new(0.0, 0.0, 1.0), Vec3::zeros(), goal, &params)?;
//! let out = step(&mut state, &params, &PlannerInput { goal, dt: 0.01, obstacle: None });
//! assert_eq!(out.position, Vec3::new(0.0, 0.0, 1.0));
//! # Ok::<(), aviary_planning::Ch5InitError>(())
//! ```

#![warn(missing_docs)]
// Units are written in brackets (`[m]`, `[m/s]`), house style; they are not links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod avoidance_sign;
pub mod ch4_params;
pub mod ch4_strategy;
pub mod ch5_params;
pub mod ch5_strategy;
pub mod node;
pub mod obstacle_avoidance;
pub mod plane_of_avoidance;
pub mod pure_pursuit;
pub mod reactive_ch4;
pub mod reactive_ch5;
pub mod reference_model;
pub mod steering_map;
pub mod strategies;
pub mod strategy;
pub mod strategy_node;
pub mod switching_rules;

pub use avoidance_sign::avoidance_sign;
pub use ch4_params::{Ch4Params, Ch4ParamsError, PursuitLaw};
pub use ch4_strategy::Ch4Strategy;
pub use ch5_params::{Ch5Params, Ch5ParamsError, DistanceSource, YawMode};
pub use ch5_strategy::Ch5Strategy;
pub use node::{PlanningNode, PlanningNodeError, PlanningOutput, PlanningStepError};
pub use obstacle_avoidance::{saturation, sliding_variable, AvoidancePlane};
pub use plane_of_avoidance::PlaneOfAvoidance;
pub use pure_pursuit::{desired_speed, goal_error, pure_pursuit_rate};
pub use reactive_ch4::{Ch4Input, Ch4Maneuver, Ch4Observation, Ch4Output, Ch4State};
pub use reactive_ch5::{
    step, AvoidanceManeuver, Ch5InitError, Ch5State, Mode, ModeSwitch, ObstacleObservation,
    PlannerInput, PlannerOutput, SwitchReason,
};
pub use reference_model::{ReferenceModel, ReferenceState};
pub use steering_map::{perpendicular_component, steering_map};
pub use strategies::StrategyVisitor;
pub use strategy::{Diagnostic, Message, Strategy, StrategyInput, StrategyOutput};
pub use strategy_node::{StrategyNode, StrategyStepError};
pub use switching_rules::SwitchingRules;
