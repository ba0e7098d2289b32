//! `reactive_ch4` as a [`Strategy`]: the chapter-4 3D reactive navigation law
//! ([`reactive_ch4::step`]: modes M1/M2, rules R1/R2, the plane of avoidance
//! `n_Pav = T_i × a(τ)` of eq. `equ:ch4:Pav` and the sliding-mode law of eq.
//! `equ:ch4:navigationLaw3D`) commanding a `nonholonomic3d` vehicle (eq.
//! `equ:ch4:model3D`, `ṡ = V a`, `ȧ = u`) directly.
//!
//! Per planning frame k it reads the vehicle's [`State`] of k — position `s`, heading
//! `a` = body x of the attitude (the sim's `nonholonomic3d` model publishes body x along
//! `a`), normalised — and the [`Obstacles`] of the last camera frame ≤ k (sensing's
//! `ellipsoids` pipeline: `d`, `ḋ`, nearest point, `T_i`, the nearest id, the heading
//! test), and publishes:
//!
//! * [`SteeringCommand`] `(V, u)` of frame k (`v<i>/steering`, what the sim applies);
//! * [`AvoidanceState`] (`v<i>/avoidance`, recorded): mode, `n_Pav`, `i_n`, `T_i(τ)`,
//!   `Γ`, `σ_d`, `d`, `(V, u)` and the constraint `a·u`;
//! * a `MODE_SWITCH` event at every switch, and a `FAULT` event (per vehicle, not
//!   fatal) when the inputs start being refused.
//!
//! **Mode codes.** `AvoidanceState::mode` and the switch events use the codes of the
//! *law*, shared with chapter 5's `TrajectoryReference::mode`: `MODE_OBSTACLE_AVOIDANCE`
//! (2) is chapter 4's **M1**, `MODE_PURE_PURSUIT` (1) its **M2** (the chapters number the
//! modes the other way round).
//!
//! **Outside numbers.** `nearest == u32::MAX` or a non-finite `d`: no obstacle. Any
//! other non-finite field (or a zero tangent): the observation is ignored by the law
//! (`observation_rejected`). A non-finite position or attitude: `V = 0`, `u = 0`
//! (`vehicle_rejected`). Nothing non-finite is ever published except `d = +∞` ("no
//! obstacle", as the message documents); a non-finite command (impossible from the law,
//! checked anyway) is replaced by the stop `(0, 0)`.

use std::convert::Infallible;

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{
    event_kind, AvoidanceState, Event, Header, Obstacles, State, SteeringCommand,
    OBSTACLES_HEADING_INTERSECTS,
};
use aviary_interfaces::scenario::{FieldError, Scenario, ScenarioError};
use aviary_interfaces::topics::{Topic, Topics};
use aviary_interfaces::vehicles::NONHOLONOMIC3D;

use crate::ch4_params::Ch4Params;
use crate::ch5_strategy::{mode_code, EVENT_SOURCE};
use crate::reactive_ch4::{self, Ch4Input, Ch4Observation, Ch4Output, Ch4State};
use crate::strategy::{Diagnostic, Strategy, StrategyInput, StrategyOutput};

/// `[sensing] kind` the strategy needs: the pipeline that publishes [`Obstacles`].
pub const ELLIPSOIDS: &str = "ellipsoids";

/// The law's observation from sensing's message: `None` when no obstacle is known
/// (`nearest == u32::MAX`) or `d` is not finite. The other fields are passed as they
/// are; the law refuses an observation with a non-finite one.
pub fn observation(o: &Obstacles) -> Option<Ch4Observation> {
    (o.has_obstacle() && o.distance.is_finite()).then(|| Ch4Observation {
        distance: o.distance,
        distance_rate: o.distance_rate,
        nearest_point: Vec3::from(o.nearest_point),
        tangent: Vec3::from(o.tangent),
        obstacle_id: o.nearest,
        heading_intersects: o.flags & OBSTACLES_HEADING_INTERSECTS != 0,
    })
}

/// The heading `a` [-] of a `nonholonomic3d` vehicle: body x of its attitude, world
/// ENU, unit; `None` when the attitude is not a finite non-zero quaternion.
pub fn heading(state: &State) -> Option<Vec3> {
    if !state.attitude.iter().all(|x| x.is_finite()) {
        return None;
    }
    (state.attitude() * Vec3::x())
        .try_normalize(0.0)
        .filter(|a| a.iter().all(|x| x.is_finite()))
}

/// The chapter-4 strategy of one vehicle.
#[derive(Debug, Clone)]
pub struct Ch4Strategy {
    params: Ch4Params,
    state: Ch4State,
    /// The previous step refused an input (the fault event is sent on the edge).
    refusing: bool,
}

impl Ch4Strategy {
    /// The law's state (mode, manoeuvre, R1 arming, goal latch).
    pub fn state(&self) -> &Ch4State {
        &self.state
    }

    /// The parameters in use.
    pub fn params(&self) -> &Ch4Params {
        &self.params
    }
}

fn finite(v: &Vec3) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// The `AvoidanceState` of a step: every quantity of the law at this step.
fn avoidance_state(
    header: Header,
    out: &Ch4Output,
    state: &Ch4State,
    a: Option<Vec3>,
    command: &SteeringCommand,
) -> AvoidanceState {
    let maneuver = state.maneuver.as_ref();
    let turn_rate = Vec3::from(command.turn_rate);
    AvoidanceState {
        header,
        plane_normal: out.plane_normal.into(),
        turn_direction: out.turn_direction.into(),
        tangent: maneuver.map_or(Vec3::zeros(), |m| m.tangent).into(),
        avoidance_sign: out.avoidance_sign,
        sliding_variable: if out.sliding_variable.is_finite() {
            out.sliding_variable
        } else {
            0.0
        },
        distance: if out.distance.is_nan() {
            f64::INFINITY
        } else {
            out.distance
        },
        speed: command.speed,
        turn_rate: command.turn_rate,
        constraint: a.map_or(0.0, |a| a.dot(&turn_rate)),
        mode: mode_code(out.mode),
        obstacle_id: maneuver
            .map(|m| m.obstacle_id)
            .or(out.obstacle_id)
            .unwrap_or(u32::MAX),
    }
}

impl Strategy for Ch4Strategy {
    const KIND: &'static str = crate::strategies::REACTIVE_CH4;
    const SUMMARY: &'static str = "thesis ch4: 3D reactive navigation of a nonholonomic \
                                   vehicle (sliding-mode law in a plane of avoidance \
                                   n_Pav = T_i × a(τ), pure pursuit, rules R1/R2), \
                                   steering (V, u) directly";
    type Config = Ch4Params;
    type Observation = Obstacles;
    type Command = SteeringCommand;
    type Error = Infallible;

    fn check_config(config: &Ch4Params) -> Result<(), FieldError> {
        config.check()
    }

    /// Every vehicle must be `nonholonomic3d` (the law commands eq. `equ:ch4:model3D`),
    /// `[sensing] kind = "ellipsoids"` (the only pipeline that gives `T_i` and the
    /// heading test), and `goal_tolerance ≥ V̄ dt / 2` for the planning step `dt`.
    fn check_scenario(config: &Ch4Params, scenario: &Scenario) -> Result<(), ScenarioError> {
        crate::strategies::require_models(scenario, Self::KIND, NONHOLONOMIC3D)?;
        crate::strategies::require_sensing(scenario, Self::KIND, ELLIPSOIDS)?;
        let schedule = aviary_interfaces::schedule::Schedule::new(scenario);
        let dt = schedule.planning_period as f64 * scenario.dt();
        let step = config.v_bar * dt;
        if config.goal_tolerance < 0.5 * step {
            return Err(scenario.section_error(
                &crate::strategies::PATH,
                FieldError::new(
                    "goal_tolerance",
                    format!(
                        "{}: must be >= V_bar dt / 2 = {} m (dt = {dt} s, the planning step), \
                         or the pursuit may fly past the goal between two steps",
                        config.goal_tolerance,
                        0.5 * step
                    ),
                ),
            ));
        }
        Ok(())
    }

    fn new(config: &Ch4Params, _scenario: &Scenario, _vehicle: usize) -> Self {
        Self {
            params: *config,
            state: Ch4State::new(),
            refusing: false,
        }
    }

    fn observation_topic(topics: &Topics, v: u32) -> Topic<Obstacles> {
        topics.obstacles(v)
    }

    fn command_topic(topics: &Topics, v: u32) -> Topic<SteeringCommand> {
        topics.steering(v)
    }

    fn step(
        &mut self,
        input: &StrategyInput<'_, Obstacles>,
    ) -> Result<StrategyOutput<SteeringCommand>, Infallible> {
        let header = input.header;
        let a = heading(input.state);
        let law_input = Ch4Input {
            position: input.state.position(),
            // A refused attitude becomes a NaN heading, which the law refuses (stop).
            heading: a.unwrap_or(Vec3::repeat(f64::NAN)),
            goal: input.goal,
            dt: input.dt,
            obstacle: observation(input.observation),
        };
        let out = reactive_ch4::step(&mut self.state, &self.params, &law_input);

        let (speed, turn_rate) =
            if out.speed.is_finite() && finite(&out.turn_rate) && !out.vehicle_rejected {
                (out.speed, out.turn_rate)
            } else {
                (0.0, Vec3::zeros())
            };
        let command = SteeringCommand {
            header,
            speed,
            turn_rate: turn_rate.into(),
        };
        let diagnostic = avoidance_state(header, &out, &self.state, a, &command);

        let v = header.vehicle;
        let mode_switch = out.switch.map(|sw| {
            let text = format!(
                "vehicle {v}: {:?} -> {:?} ({:?}) at d = {:.3} m",
                sw.from, sw.to, sw.reason, diagnostic.distance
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

        let refusing = out.observation_rejected || out.vehicle_rejected;
        let fault = (refusing && !self.refusing).then(|| {
            let what = if out.vehicle_rejected {
                "non-finite state (position or attitude): stopping (V = 0, u = 0)"
            } else {
                "invalid obstacle observation (non-finite or zero tangent): ignored"
            };
            Event::new(
                header,
                event_kind::FAULT,
                0,
                0.0,
                EVENT_SOURCE,
                &format!("vehicle {v}: reactive_ch4: {what}"),
            )
        });
        self.refusing = refusing;

        Ok(StrategyOutput {
            command,
            diagnostic: Some(Diagnostic::Avoidance(diagnostic)),
            mode_switch,
            fault,
        })
    }
}
