//! The chapter-4 3D reactive navigation strategy: mode machine M1/M2 with rules R1/R2
//! and the step of the law (thesis §"Navigation Strategy in 3D").
//!
//! Chapter 4 numbers the modes the other way round from chapter 5:
//! * **M1** — obstacle avoidance ([`Mode::ObstacleAvoidance`]), eq.
//!   `equ:ch4:navigationLaw3D` in the plane of avoidance fixed at `τ`
//!   (`plane_of_avoidance`);
//! * **M2** — pure pursuit of `G` at `V̄` ([`Mode::PurePursuit`], law
//!   [`PursuitLaw`]).
//!
//! The law drives the vehicle of eq. `equ:ch4:model3D` directly: each [`step`] takes the
//! vehicle's position `s` and heading `a` at the frame time, evaluates the rules and
//! returns `(V, u)` to hold over the step. All state is in [`Ch4State`]; re-running a
//! frame from a cloned state reproduces it bit for bit. `d` and `ḋ` are the observed
//! ones (the thesis: `d` from sensors, `ḋ` numerically).
//!
//! ## Rules as events
//! * **R1** says `d` *reduces to* `C`: a crossing. It is armed for every obstacle
//!   except the one it last fired for, which is re-armed once, in M2, its `d > C + tol`
//!   (or no obstacle is observed). Without this, leaving M1 by R2 at `d ≤ d₀ + ε < C`
//!   with a heading that grazes the obstacle (`ḋ` slightly negative) would re-enter M1 at
//!   once with a new plane. A *different* obstacle (another `obstacle_id`) is armed at
//!   once: Assumption 2 keeps obstacles apart so that its `d = C` comes after the first
//!   one's manoeuvre.
//! * **Guard** (not in the thesis): in M2, `d < d₀ − ε ∧ ḋ < 0` enters M1 even when R1 is
//!   disarmed, so an obstacle the vehicle closes in on below the band the law keeps is
//!   still avoided.
//! * **R2** says the heading *becomes* directed at `G`: it fires only after the heading
//!   has left the goal cone (angle ≥ ε̄) during the manoeuvre. Otherwise an M1 entered at
//!   `d ≤ d₀ + ε` (guard, or an obstacle first seen late) would end at once, still heading
//!   at the obstacle — at R1 the heading points at `G` (Assumption 1).
//! * Losing the observation in M1 returns to M2 ([`SwitchReason::ObstacleLost`]), and so
//!   does an observation of another obstacle ([`SwitchReason::ObstacleChanged`]): the
//!   law needs `d` of the obstacle it follows. At most one switch per step.
//!
//! ## At the goal
//! The thesis asks `s(t_f) = G`; a vehicle at `V̄` with `R_min > 0` cannot stop on a point
//! while moving. Within `goal_tolerance` of `G` in M2 the goal counts as reached and the
//! step returns `V = 0`, `u = 0` (a feasible input of eq. `equ:ch4:model3D`, `V ∈ [0,
//! V_max]`), latched until the goal moves by more than the tolerance.

use aviary_interfaces::math::Vec3;

use crate::ch4_params::{Ch4Params, PursuitLaw};
use crate::obstacle_avoidance::sliding_variable;
use crate::plane_of_avoidance::PlaneOfAvoidance;
use crate::pure_pursuit::{goal_error, pure_pursuit_rate};
use crate::reactive_ch5::{Mode, ModeSwitch, SwitchReason};
use crate::switching_rules::{heading_angle_to_goal, SwitchingRules};

/// The obstacle observation of one step (from sensing), world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ch4Observation {
    /// `d` [m]: distance from the vehicle to the obstacle (≥ 0).
    pub distance: f64,
    /// `ḋ` [m/s]: its rate.
    pub distance_rate: f64,
    /// Nearest obstacle point `p_n` [m], world ENU.
    pub nearest_point: Vec3,
    /// `T_i` [-]: a tangent from the vehicle to the obstacle's boundary, world ENU; any
    /// non-zero length.
    pub tangent: Vec3,
    /// Which fitted obstacle this is (stable while the same obstacle is observed).
    pub obstacle_id: u32,
    /// Whether the ray `s + t a`, `t > 0`, hits this obstacle (its fitted shape), for the
    /// heading `a` that `tangent` was computed with.
    pub heading_intersects: bool,
}

/// Inputs of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ch4Input {
    /// `s` [m], world ENU: the vehicle's position.
    pub position: Vec3,
    /// `a` [-], world ENU: the vehicle's heading; any non-zero length (normalised here).
    pub heading: Vec3,
    /// `G` [m], world ENU. Non-finite: `V = 0`, `u = 0`.
    pub goal: Vec3,
    /// Step length [s] (used by [`PursuitLaw::MaxRate`]); the law holds for any value.
    pub dt: f64,
    /// The obstacle observation; `None` when no obstacle is known. One with a non-finite
    /// field, negative distance or zero tangent is ignored (and reported in
    /// [`Ch4Output::observation_rejected`]).
    pub obstacle: Option<Ch4Observation>,
}

/// Data of an M1 manoeuvre, fixed at `τ` except `left_goal_cone`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ch4Maneuver {
    /// `n_Pav` and `Γ`.
    pub plane: PlaneOfAvoidance,
    /// The obstacle being avoided.
    pub obstacle_id: u32,
    /// `T_i` at `τ` [-], unit, world ENU.
    pub tangent: Vec3,
    /// `s(τ)` [m], world ENU: a point of `P_av`.
    pub switch_position: Vec3,
    /// Whether the heading has left the goal cone (angle ≥ ε̄) since `τ` (arms R2).
    pub left_goal_cone: bool,
}

/// Strategy state (everything that persists between steps).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Ch4State {
    /// `Some` in M1.
    pub maneuver: Option<Ch4Maneuver>,
    /// The obstacle R1 last fired for, while R1 is disarmed for it (module doc).
    pub r1_disarmed_for: Option<u32>,
    /// The goal [m] once reached (within `goal_tolerance`); cleared when the goal moves.
    pub reached_goal: Option<Vec3>,
}

/// The vehicle input and everything a recording must show, for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ch4Output {
    /// `V` [m/s] to hold over the step: `V̄`, or 0 at the goal.
    pub speed: f64,
    /// `u` [1/s], world ENU, to hold over the step: `a·u = 0`, `‖u‖ ≤ ū` (to rounding).
    pub turn_rate: Vec3,
    /// Mode during the step.
    pub mode: Mode,
    /// `Some` when the mode changed at this step.
    pub switch: Option<ModeSwitch>,
    /// `n_Pav` [-], unit, world ENU, in M1; zero in M2.
    pub plane_normal: Vec3,
    /// `i_n(t)` [-], unit, world ENU, in M1; zero in M2.
    pub turn_direction: Vec3,
    /// `Γ` [-] in M1; 0 in M2.
    pub avoidance_sign: f64,
    /// `σ_d = ḋ + χ(d − d₀)` [m/s] of the observed obstacle; 0 without one.
    pub sliding_variable: f64,
    /// `d` [m] used; `+∞` without an obstacle.
    pub distance: f64,
    /// `ḋ` [m/s] used; 0 without an obstacle.
    pub distance_rate: f64,
    /// The observed obstacle's id, if any.
    pub obstacle_id: Option<u32>,
    /// The goal is reached (within `goal_tolerance`).
    pub goal_reached: bool,
    /// The input carried an invalid observation, which was ignored.
    pub observation_rejected: bool,
    /// The vehicle's position or heading was not finite (or the heading zero): `V = 0`,
    /// `u = 0`, the state is unchanged.
    pub vehicle_rejected: bool,
}

impl Ch4State {
    /// The initial state: M2 (pure pursuit), R1 armed, goal not reached.
    pub fn new() -> Self {
        Self::default()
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

fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn valid(o: &Ch4Observation) -> bool {
    o.distance.is_finite()
        && o.distance >= 0.0
        && o.distance_rate.is_finite()
        && finite(&o.nearest_point)
        && finite(&o.tangent)
        && o.tangent.norm() > 0.0
}

/// `u` of mode M2 [1/s]: `min(ū, k θ) F(a, p_e)` with `k = 1/dt` ([`PursuitLaw::MaxRate`])
/// or the gain; a goal exactly behind turns to the deterministic fallback side.
fn pursuit_rate(params: &Ch4Params, heading: &Vec3, p_e: &Vec3, dt: f64) -> Vec3 {
    match params.pursuit {
        PursuitLaw::Proportional { gain } => {
            let unit = pure_pursuit_rate(1.0, heading, p_e, 0.0);
            let theta = heading_angle_to_goal(heading, p_e);
            unit * params.u_bar.min(gain * theta)
        }
        _ => pure_pursuit_rate(params.u_bar, heading, p_e, dt),
    }
}

/// One step (see the module doc): rules, law, `(V, u)` for the step. `params` should have
/// passed [`Ch4Params::validate`]; the step never panics.
pub fn step(state: &mut Ch4State, params: &Ch4Params, input: &Ch4Input) -> Ch4Output {
    let observation = input.obstacle.filter(valid);
    let observation_rejected = input.obstacle.is_some() && observation.is_none();
    let (d, d_dot) = observation
        .map(|o| (o.distance, o.distance_rate))
        .unwrap_or((f64::INFINITY, 0.0));
    let sigma_d = if observation.is_some() {
        sliding_variable(d, d_dot, params.d0, params.gamma, params.delta)
    } else {
        0.0
    };
    let heading = input.heading.try_normalize(0.0).filter(finite);
    let (Some(a), true) = (heading, finite(&input.position)) else {
        return Ch4Output {
            speed: 0.0,
            turn_rate: Vec3::zeros(),
            mode: state.mode(),
            switch: None,
            plane_normal: Vec3::zeros(),
            turn_direction: Vec3::zeros(),
            avoidance_sign: 0.0,
            sliding_variable: sigma_d,
            distance: d,
            distance_rate: d_dot,
            obstacle_id: observation.map(|o| o.obstacle_id),
            goal_reached: state.reached_goal.is_some(),
            observation_rejected,
            vehicle_rejected: true,
        };
    };
    let s = input.position;
    let goal_ok = finite(&input.goal);
    let p_e = if goal_ok {
        goal_error(&input.goal, &s)
    } else {
        Vec3::zeros()
    };
    if let Some(reached) = state.reached_goal {
        if !goal_ok || (reached - input.goal).norm() > params.goal_tolerance {
            state.reached_goal = None;
        }
    }

    let rules = SwitchingRules::from(params);
    let from = state.mode();
    let mut reason = None;
    match (state.maneuver.as_mut(), observation) {
        (None, observation) => {
            if let Some(id) = state.r1_disarmed_for {
                let rearm = observation.is_none_or(|o| {
                    o.obstacle_id != id || o.distance > params.c + params.r1_tolerance
                });
                if rearm {
                    state.r1_disarmed_for = None;
                }
            }
            if let Some(o) = observation {
                let armed = state.r1_disarmed_for != Some(o.obstacle_id);
                let r1 = armed && rules.r1_fires(d, d_dot);
                if r1 || rules.guard_fires(d, d_dot) {
                    state.maneuver = Some(Ch4Maneuver {
                        plane: PlaneOfAvoidance::at_switch(
                            &a,
                            &o.tangent,
                            &s,
                            &o.nearest_point,
                            o.heading_intersects,
                        ),
                        obstacle_id: o.obstacle_id,
                        tangent: o.tangent.normalize(),
                        switch_position: s,
                        left_goal_cone: false,
                    });
                    state.r1_disarmed_for = Some(o.obstacle_id);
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
        (Some(_), None) => {
            state.maneuver = None;
            reason = Some(SwitchReason::ObstacleLost);
        }
        (Some(m), Some(o)) if o.obstacle_id != m.obstacle_id => {
            state.maneuver = None;
            reason = Some(SwitchReason::ObstacleChanged);
        }
        (Some(m), Some(_)) => {
            let angle = heading_angle_to_goal(&a, &p_e);
            if angle >= params.epsilon_bar {
                m.left_goal_cone = true;
            }
            if m.left_goal_cone && rules.r2_fires(d, angle) {
                state.maneuver = None;
                reason = Some(SwitchReason::R2HeadingToGoal);
            }
        }
    }

    let to = state.mode();
    let mut out = Ch4Output {
        speed: params.v_bar,
        turn_rate: Vec3::zeros(),
        mode: to,
        switch: reason.map(|reason| ModeSwitch { from, to, reason }),
        plane_normal: Vec3::zeros(),
        turn_direction: Vec3::zeros(),
        avoidance_sign: 0.0,
        sliding_variable: sigma_d,
        distance: d,
        distance_rate: d_dot,
        obstacle_id: observation.map(|o| o.obstacle_id),
        goal_reached: state.reached_goal.is_some(),
        observation_rejected,
        vehicle_rejected: false,
    };
    match &state.maneuver {
        Some(m) => {
            out.plane_normal = m.plane.normal;
            out.turn_direction = m.plane.turn_direction(&a);
            out.avoidance_sign = m.plane.sign;
            out.turn_rate = m.plane.turn_rate(&a, sigma_d, params.u_bar);
        }
        None if !goal_ok || state.reached_goal.is_some() => out.speed = 0.0,
        None => out.turn_rate = pursuit_rate(params, &a, &p_e, input.dt),
    }
    out
}
