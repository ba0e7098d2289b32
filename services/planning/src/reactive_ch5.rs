//! The chapter-5 reactive trajectory generator: mode machine M1/M2 with rules R1/R2 and
//! the planner step.
//!
//! Each [`step`] takes the reference state at the frame time `t_k`, evaluates the rules,
//! computes `V₀` and `Ω` from the active law, returns `(p_r, v_r, a_r, ψ_r)` **at `t_k`**
//! (so `a_r` uses the `Ω` actually applied), then advances the state to `t_k + dt`.
//! All state is in [`Ch5State`]; re-running a frame from a cloned state reproduces it bit
//! for bit.
//!
//! ## Distance `d`
//! The thesis defines `d` from the reference position `p_r`. With the default
//! [`DistanceSource::ReferenceGradient`] the planner recomputes, every step (100 Hz), `d =
//! ‖p_r − p_nearest‖` from the latest observed nearest point (30 Hz) and `ḋ = V s_r·(p_r −
//! p_nearest)/d`, the exact rate for a static obstacle; the observation's own `d`, `ḋ`
//! (measured from the vehicle) are used with [`DistanceSource::Observed`].
//!
//! ## Rules as events
//! * R1 says `d` *reduces to* `C`: a crossing. It is armed at start and re-armed once `d >
//!   C + tol` (or no obstacle is known) in M1; it fires on `d ≤ C + tol ∧ ḋ < 0` and then
//!   disarms. Without this, leaving M2 at `d ≈ d₀ < C` with a heading that grazes the
//!   obstacle (`ḋ` slightly negative) would re-enter M2 at once with a new plane.
//! * Guard (not in the thesis): while disarmed, `d < d₀ − ε ∧ ḋ < 0` re-enters M2, so a
//!   second obstacle met inside the first one's C-neighbourhood is still avoided.
//! * R2 says `s_r` *becomes* directed at the goal: it fires only after `s_r` has left the
//!   goal cone (angle ≥ ε̄) during the manoeuvre. Otherwise an M2 entered at `d ≤ d₀ + ε`
//!   (obstacle first seen late) would end at once, still heading at the obstacle.
//! * Losing the observation in M2 returns to M1 ([`SwitchReason::ObstacleLost`]).

use aviary_interfaces::math::Vec3;

use crate::ch5_params::{finite, Ch5Params, Ch5ParamsError, DistanceSource, YawMode};
use crate::obstacle_avoidance::{sliding_variable, AvoidancePlane};
use crate::pure_pursuit::{desired_speed, goal_error, pure_pursuit_rate};
use crate::reference_model::{perpendicular_rate, ReferenceState};
use crate::switching_rules::{heading_angle_to_goal, SwitchingRules};

/// Latest obstacle observation (from sensing), world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleObservation {
    /// `d` [m]: distance from the vehicle to the nearest obstacle point.
    pub distance: f64,
    /// `ḋ` [m/s]: its rate.
    pub distance_rate: f64,
    /// Nearest obstacle point [m], world ENU.
    pub nearest_point: Vec3,
    /// Safe direction `i_T` [-], world ENU; any non-zero length (normalised here).
    pub safe_direction: Vec3,
    /// The heading ray meets the obstacle (sensing's test along the direction of
    /// motion): the case split of `Γ` ([`crate::avoidance_sign`]).
    pub heading_intersects: bool,
}

impl ObstacleObservation {
    /// The observation in a `Perception` message; `None` when it knows no obstacle.
    pub fn from_perception(p: &aviary_interfaces::msgs::Perception) -> Option<Self> {
        (p.obstacle_seen != 0).then(|| ObstacleObservation {
            distance: p.distance,
            distance_rate: p.distance_rate,
            nearest_point: Vec3::from(p.nearest_point),
            safe_direction: Vec3::from(p.safe_direction),
            heading_intersects: p.heading_intersects != 0,
        })
    }
}

/// Inputs of one planner step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerInput {
    /// `p_goal` [m], world ENU. Non-finite: the reference decelerates and holds its heading.
    pub goal: Vec3,
    /// Step length [s]; non-finite or ≤ 0 does not advance the state.
    pub dt: f64,
    /// Latest obstacle observation; `None` when no obstacle is known. An observation with
    /// a non-finite field, negative distance or zero safe direction is ignored (and
    /// reported in [`PlannerOutput::observation_rejected`]).
    pub obstacle: Option<ObstacleObservation>,
}

/// Navigation mode (shared with `reactive_ch4`, which numbers the modes the other way
/// round).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Mode {
    /// Pure pursuit: ch. 5 M1, `Ω = Ω_PP`; ch. 4 M2.
    PurePursuit,
    /// Obstacle avoidance: ch. 5 M2, `Ω = Ω_OA`; ch. 4 M1, eq. `equ:ch4:navigationLaw3D`.
    ObstacleAvoidance,
}

/// Why the mode changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SwitchReason {
    /// R1: `d` reached `C` (± tolerance) with `ḋ < 0`.
    R1ReachedC,
    /// Guard: `d < d₀ − ε` with `ḋ < 0` while R1 was disarmed.
    GuardInsideBand,
    /// R2: `d ≤ d₀ + ε` and the heading became directed at the goal.
    R2HeadingToGoal,
    /// No valid observation while in M2.
    ObstacleLost,
    /// `avoidance_enabled` turned off while in M2.
    AvoidanceDisabled,
    /// The observation is of another obstacle than the one being avoided (ch. 4 only,
    /// which identifies obstacles).
    ObstacleChanged,
}

/// A mode change, for the process to publish as an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModeSwitch {
    /// Mode before the step.
    pub from: Mode,
    /// Mode during the step.
    pub to: Mode,
    /// Rule that fired.
    pub reason: SwitchReason,
}

/// Data of an M2 manoeuvre, fixed at `t_s1` except `left_goal_cone`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AvoidanceManeuver {
    /// `P_av` and `Γ`.
    pub plane: AvoidancePlane,
    /// `i_T` at `t_s1` [-], unit, world ENU.
    pub safe_direction: Vec3,
    /// `p_r(t_s1)` [m], world ENU: a point of `P_av`.
    pub switch_position: Vec3,
    /// Whether the heading has left the goal cone (angle ≥ ε̄) since `t_s1` (arms R2).
    pub left_goal_cone: bool,
}

/// Planner state (everything that persists between steps).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ch5State {
    /// `p_r`, `s_r`, `V` at the next frame time.
    pub reference: ReferenceState,
    /// `Some` in M2.
    pub maneuver: Option<AvoidanceManeuver>,
    /// R1 armed (see module doc).
    pub r1_armed: bool,
    /// The goal [m] once reached (within `goal_tolerance`); cleared when the goal moves.
    pub reached_goal: Option<Vec3>,
    /// Last `ψ_r` [rad].
    pub yaw: f64,
}

/// Reference and diagnostics of one step, at the frame time `t_k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerOutput {
    /// `p_r` [m], world ENU.
    pub position: Vec3,
    /// `v_r = V s_r` [m/s], world ENU.
    pub velocity: Vec3,
    /// `a_r = c_v tanh(μ(V₀−V)) s_r + V Ω` [m/s²], world ENU.
    pub acceleration: Vec3,
    /// `ψ_r` [rad].
    pub yaw: f64,
    /// `s_r` [-], unit, world ENU.
    pub heading: Vec3,
    /// `V` [m/s].
    pub speed: f64,
    /// `V₀` [m/s] applied over the step.
    pub desired_speed: f64,
    /// `Ω` [1/s] applied over the step, world ENU.
    pub omega: Vec3,
    /// `d` [m] used by the rules and law; `+∞` without an obstacle.
    pub distance: f64,
    /// `ḋ` [m/s] used; 0 without an obstacle.
    pub distance_rate: f64,
    /// Mode during the step.
    pub mode: Mode,
    /// `Some` when the mode changed at this step.
    pub switch: Option<ModeSwitch>,
    /// The goal is reached (within `goal_tolerance`).
    pub goal_reached: bool,
    /// The input carried an invalid observation, which was ignored.
    pub observation_rejected: bool,
}

/// Why [`Ch5State::new`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Ch5InitError {
    /// Invalid parameters.
    #[error(transparent)]
    Params(#[from] Ch5ParamsError),
    /// A non-finite initial vector.
    #[error("initial {field} is not finite")]
    NonFinite {
        /// `position`, `velocity` or `goal`.
        field: &'static str,
    },
}

impl Ch5State {
    /// Initial state from the vehicle's position [m] and velocity [m/s] (world ENU) and
    /// the goal [m] (ch. 5 remark on initial conditions, see
    /// [`ReferenceState::from_vehicle`]); starts in M1 with R1 armed. Validates `params`.
    pub fn new(
        position: Vec3,
        velocity: Vec3,
        goal: Vec3,
        params: &Ch5Params,
    ) -> Result<Self, Ch5InitError> {
        params.validate()?;
        for (field, v) in [
            ("position", &position),
            ("velocity", &velocity),
            ("goal", &goal),
        ] {
            if !finite(v) {
                return Err(Ch5InitError::NonFinite { field });
            }
        }
        let reference = ReferenceState::from_vehicle(position, velocity, goal, params.hover_speed);
        let yaw = match params.yaw {
            YawMode::Fixed(yaw) => yaw,
            _ => reference.heading.y.atan2(reference.heading.x),
        };
        Ok(Self {
            reference,
            maneuver: None,
            r1_armed: true,
            reached_goal: None,
            yaw,
        })
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        if self.maneuver.is_some() {
            Mode::ObstacleAvoidance
        } else {
            Mode::PurePursuit
        }
    }
}

fn valid(o: &ObstacleObservation) -> bool {
    o.distance.is_finite()
        && o.distance >= 0.0
        && o.distance_rate.is_finite()
        && finite(&o.nearest_point)
        && finite(&o.safe_direction)
        && o.safe_direction.norm() > 0.0
}

/// `(d, ḋ)` per the chosen [`DistanceSource`].
fn distance_and_rate(
    params: &Ch5Params,
    reference: &ReferenceState,
    o: &ObstacleObservation,
) -> (f64, f64) {
    match params.distance_source {
        DistanceSource::Observed => (o.distance, o.distance_rate),
        _ => {
            let rel = reference.position - o.nearest_point;
            let d = rel.norm();
            let d_dot = if d > 0.0 {
                reference.speed * reference.heading.dot(&rel) / d
            } else {
                -reference.speed.abs()
            };
            (d, d_dot)
        }
    }
}

/// One planner step (see the module doc): rules, law, reference at `t_k`, advance by `dt`.
/// `params` should have passed [`Ch5Params::validate`]; the step never panics.
pub fn step(state: &mut Ch5State, params: &Ch5Params, input: &PlannerInput) -> PlannerOutput {
    let reference = state.reference;
    let goal_ok = finite(&input.goal);
    let observation = input.obstacle.filter(valid);
    let (d, d_dot) = observation
        .map(|o| distance_and_rate(params, &reference, &o))
        .unwrap_or((f64::INFINITY, 0.0));
    let p_e = if goal_ok {
        goal_error(&input.goal, &reference.position)
    } else {
        Vec3::zeros()
    };
    if let Some(reached) = state.reached_goal {
        if !goal_ok || (reached - input.goal).norm() > params.goal_tolerance {
            state.reached_goal = None;
        }
    }

    let from = state.mode();
    let mut reason = None;
    match (state.maneuver.as_mut(), observation) {
        (None, observation) => {
            if d > params.c + params.r1_tolerance {
                state.r1_armed = true;
            }
            if let (true, Some(o)) = (params.avoidance_enabled, observation) {
                let rules = SwitchingRules::from(params);
                let r1 = state.r1_armed && rules.r1_fires(d, d_dot);
                if r1 || rules.guard_fires(d, d_dot) {
                    let safe_direction = o.safe_direction.normalize();
                    state.maneuver = Some(AvoidanceManeuver {
                        plane: AvoidancePlane::at_switch(
                            &reference.heading,
                            &safe_direction,
                            &reference.position,
                            &o.nearest_point,
                            o.heading_intersects,
                        ),
                        safe_direction,
                        switch_position: reference.position,
                        left_goal_cone: false,
                    });
                    state.r1_armed = false;
                    reason = Some(if r1 {
                        SwitchReason::R1ReachedC
                    } else {
                        SwitchReason::GuardInsideBand
                    });
                }
            }
            if state.maneuver.is_none() && goal_ok && p_e.norm() <= params.goal_tolerance {
                state.reached_goal = Some(input.goal);
            }
        }
        (Some(_), _) if !params.avoidance_enabled => {
            state.maneuver = None;
            reason = Some(SwitchReason::AvoidanceDisabled);
        }
        (Some(_), None) => {
            state.maneuver = None;
            reason = Some(SwitchReason::ObstacleLost);
        }
        (Some(m), Some(_)) => {
            let angle = heading_angle_to_goal(&reference.heading, &p_e);
            if angle >= params.epsilon_bar {
                m.left_goal_cone = true;
            }
            if m.left_goal_cone && SwitchingRules::from(params).r2_fires(d, angle) {
                state.maneuver = None;
                reason = Some(SwitchReason::R2HeadingToGoal);
            }
        }
    }

    let (v0, omega) = if !goal_ok || state.reached_goal.is_some() {
        (0.0, Vec3::zeros())
    } else {
        let v0 = desired_speed(params.v_bar, params.mu, &p_e);
        let omega = match &state.maneuver {
            None => pure_pursuit_rate(params.omega_max, &reference.heading, &p_e, input.dt),
            Some(m) => {
                let sigma_d = sliding_variable(d, d_dot, params.d0, params.gamma, params.delta);
                m.plane
                    .rate(&reference.heading, sigma_d, params.omega_max, params.mu)
            }
        };
        (v0, perpendicular_rate(&reference.heading, &omega))
    };

    let yaw = match params.yaw {
        YawMode::Fixed(yaw) => yaw,
        _ if reference.heading.xy().norm() > 1e-6 => reference.heading.y.atan2(reference.heading.x),
        _ => state.yaw,
    };
    state.yaw = yaw;

    let model = params.reference_model();
    let to = state.mode();
    let output = PlannerOutput {
        position: reference.position,
        velocity: reference.velocity(),
        acceleration: reference.acceleration(&model, v0, &omega),
        yaw,
        heading: reference.heading,
        speed: reference.speed,
        desired_speed: v0,
        omega,
        distance: d,
        distance_rate: d_dot,
        mode: to,
        switch: reason.map(|reason| ModeSwitch { from, to, reason }),
        goal_reached: state.reached_goal.is_some(),
        observation_rejected: input.obstacle.is_some() && observation.is_none(),
    };
    state.reference = reference.advance(&model, v0, &omega, input.dt);
    output
}
