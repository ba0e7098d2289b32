//! The planning node of a `reactive_ch5` scenario: the per-frame logic of the planning
//! process for the chapter-5 strategy, with no IPC in it.
//!
//! For every vehicle it joins the state of each planning frame k (the trigger) with the
//! perception of the last camera frame ≤ k and steps the ch5 reactive generator
//! ([`Ch5Strategy`]: rules R1/R2, pure pursuit eq. `equ:ch5:u_pp` or the avoidance law
//! eq. `equ:ch5:navigationLaw3D`, reference model eq. `equ:ch5:model3D`); it builds the
//! messages the process publishes: the [`TrajectoryReference`] (p_r, v_r, a_r, ψ_r)
//! stamped with the trigger's frame and sim time, and a `MODE_SWITCH` [`Event`] when the
//! mode changed. Header `seq` is left 0 (the bus fills it). It is
//! [`StrategyNode<Ch5Strategy>`] under ch. 5 names (benches and tests use them); the
//! process and `aviary resim` run [`StrategyNode`] of the scenario's strategy.
//!
//! ```
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use aviary_interfaces::scenario::Scenario;
//! use aviary_planning::node::PlanningNode;
//!
//! let text = include_str!("../../../sim/scenarios/default.toml");
//! let scenario = Scenario::from_toml_str(text, "default.toml")?;
//! let mut node = PlanningNode::new(&scenario)?;
//! // node.push_state(0, state); node.push_perception(0, perception);
//! while let Some(out) = node.next_output(0)? {
//!     let _reference = out.reference; // publish
//! }
//! # Ok(()) }
//! ```

use aviary_interfaces::msgs::{Event, Perception, State, TrajectoryReference};
use aviary_interfaces::scenario::{Scenario, ScenarioError};

use crate::ch5_params::Ch5Params;
pub use crate::ch5_strategy::{mode_code, Ch5Strategy, EVENT_SOURCE};
use crate::reactive_ch5::Ch5InitError;
use crate::strategy_node::{StrategyNode, StrategyStepError};

/// Why [`PlanningNode::new`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanningNodeError {
    /// The scenario's `[strategy]` is not a valid `reactive_ch5` table.
    #[error("strategy: {0}")]
    Strategy(#[from] ScenarioError),
}

pub use aviary_interfaces::schedule::UnknownVehicle;

/// Why [`PlanningNode::next_output`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanningStepError {
    /// See [`UnknownVehicle`].
    #[error(transparent)]
    UnknownVehicle(#[from] UnknownVehicle),
    /// The planner could not start from the vehicle's first state (non-finite state).
    #[error("vehicle {vehicle}: planner init: {source}")]
    Init {
        /// Vehicle index.
        vehicle: usize,
        /// What [`crate::Ch5State::new`] said.
        source: Ch5InitError,
    },
}

impl From<StrategyStepError<Ch5InitError>> for PlanningStepError {
    fn from(e: StrategyStepError<Ch5InitError>) -> Self {
        match e {
            StrategyStepError::UnknownVehicle(u) => Self::UnknownVehicle(u),
            StrategyStepError::Strategy { vehicle, source } => Self::Init { vehicle, source },
        }
    }
}

/// What one planning step of one vehicle publishes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanningOutput {
    /// p_r, v_r, a_r, ψ_r at the step's frame (on `/v<i>/reference`).
    pub reference: TrajectoryReference,
    /// A `MODE_SWITCH` event (`code` = new mode, `value` = old mode) when the mode changed
    /// at this step (on `/v<i>/events`).
    pub mode_switch: Option<Event>,
}

/// The planning role of a `reactive_ch5` scenario: parameters, goals and, per vehicle,
/// the planner state (created at the vehicle's first planning frame) and the input join.
/// Everything a step depends on is in here, so the same inputs give the same outputs,
/// bit for bit.
#[derive(Debug, Clone)]
pub struct PlanningNode {
    inner: StrategyNode<Ch5Strategy>,
}

impl PlanningNode {
    /// The node of `scenario` (its `[strategy]`, vehicle goals, rates); validates the
    /// planner parameters and that the strategy is `reactive_ch5`.
    pub fn new(scenario: &Scenario) -> Result<Self, PlanningNodeError> {
        Ok(Self {
            inner: StrategyNode::new(scenario)?,
        })
    }

    /// Planner parameters in use.
    pub fn params(&self) -> &Ch5Params {
        self.inner.config()
    }

    /// Number of vehicles.
    pub fn vehicles(&self) -> usize {
        self.inner.vehicles()
    }

    /// Planner step [s].
    pub fn dt(&self) -> f64 {
        self.inner.dt()
    }

    /// A state of vehicle `v` (in frame order); only planning frames trigger a step.
    pub fn push_state(&mut self, v: usize, state: State) -> Result<(), UnknownVehicle> {
        self.inner.push_state(v, state)
    }

    /// A perception of vehicle `v` (in frame order).
    pub fn push_perception(
        &mut self,
        v: usize,
        perception: Perception,
    ) -> Result<(), UnknownVehicle> {
        self.inner.push_observation(v, perception)
    }

    /// Runs vehicle `v`'s next due step, if its inputs are there: `None` while the
    /// oldest pending planning frame still waits for its perception. Call until `None`.
    pub fn next_output(&mut self, v: usize) -> Result<Option<PlanningOutput>, PlanningStepError> {
        Ok(self.inner.next_output(v)?.map(|o| PlanningOutput {
            reference: o.command,
            mode_switch: o.mode_switch,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aviary_interfaces::msgs::{event_kind, Header, MODE_OBSTACLE_AVOIDANCE, MODE_PURE_PURSUIT};
    use aviary_interfaces::schedule::Schedule;

    const DEFAULT: &str = include_str!("../../../sim/scenarios/default.toml");

    fn scenario() -> Scenario {
        Scenario::from_toml_str(DEFAULT, "default.toml").expect("the shipped default is valid")
    }

    /// A vehicle flying along +y from the scenario start, one state per state frame.
    fn state(sc: &Scenario, frame: u64) -> State {
        let t = frame as f64 * sc.dt();
        let start = sc.vehicles[0].start;
        State {
            header: Header::new(0, frame, Schedule::new(sc).stamp_ns(frame), 0),
            position: [start[0], start[1] + 0.4 * t, start[2]],
            velocity: [0.0, 0.4, 0.0],
            attitude: [1.0, 0.0, 0.0, 0.0],
            clearance: f64::INFINITY,
            ..Default::default()
        }
    }

    /// The sphere ahead, seen from the state of `frame`.
    fn perception(sc: &Scenario, frame: u64) -> Perception {
        let s = state(sc, frame);
        let nearest = [0.0, 3.5, 2.0];
        let d = (0..3)
            .map(|i| (s.position[i] - nearest[i]).powi(2))
            .sum::<f64>()
            .sqrt();
        Perception {
            header: Header::new(0, frame, s.header.stamp_ns, 0),
            distance: d,
            distance_rate: -0.4,
            nearest_point: nearest,
            safe_direction: [0.0, 2.0, -1.0],
            cloud_points: 100,
            obstacle_seen: 1,
            heading_intersects: 1,
            remembered_points: 0,
        }
    }

    /// Feeds frames 0..=last as the processes publish them (states every state
    /// period, perceptions every camera period) and collects every output.
    fn fly(sc: &Scenario, last: u64) -> Vec<PlanningOutput> {
        let sch = Schedule::new(sc);
        let mut node = PlanningNode::new(sc).expect("valid strategy");
        let mut outs = Vec::new();
        for f in 0..=last {
            if Schedule::due(sch.state_period, f) {
                node.push_state(0, state(sc, f)).expect("vehicle 0");
            }
            if Schedule::due(sch.camera_period(0), f) {
                node.push_perception(0, perception(sc, f))
                    .expect("vehicle 0");
            }
            while let Some(o) = node.next_output(0).expect("step") {
                outs.push(o);
            }
        }
        outs
    }

    #[test]
    fn outputs_appear_exactly_at_planning_frames_with_the_trigger_stamp() {
        let sc = scenario();
        let sch = Schedule::new(&sc);
        let last = 400;
        let outs = fly(&sc, last);
        let frames: Vec<u64> = outs.iter().map(|o| o.reference.header.frame).collect();
        let expected: Vec<u64> = (0..=last)
            .filter(|f| Schedule::due(sch.planning_period, *f))
            .collect();
        assert_eq!(frames, expected);
        for o in &outs {
            let h = o.reference.header;
            assert_eq!(
                h.stamp_ns,
                sch.stamp_ns(h.frame),
                "stamp of the trigger state"
            );
            assert_eq!((h.vehicle, h.seq, h.frame_id), (0, 0, 0));
        }
        assert_eq!(
            outs[0].reference.position, sc.vehicles[0].start,
            "p_r(0) = p(0)"
        );
    }

    #[test]
    fn a_step_waits_for_the_perception_of_its_last_camera_frame() {
        let sc = scenario();
        let mut node = PlanningNode::new(&sc).expect("valid strategy");
        node.push_state(0, state(&sc, 0)).expect("vehicle 0");
        node.push_state(0, state(&sc, 10)).expect("vehicle 0");
        assert_eq!(node.next_output(0), Ok(None), "no perception yet");
        node.push_perception(0, perception(&sc, 0))
            .expect("vehicle 0");
        let mut frames = Vec::new();
        while let Some(o) = node.next_output(0).expect("step") {
            frames.push(o.reference.header.frame);
        }
        assert_eq!(frames, [0, 10]);
    }

    #[test]
    fn mode_switches_become_events_with_the_reference_header() {
        let sc = scenario();
        let outs = fly(&sc, 9000);
        let switches: Vec<_> = outs
            .iter()
            .filter_map(|o| o.mode_switch.map(|e| (o, e)))
            .collect();
        assert!(!switches.is_empty(), "the sphere ahead triggers R1");
        let (o, e) = switches[0];
        assert_eq!(e.header, o.reference.header);
        assert_eq!(e.kind, event_kind::MODE_SWITCH);
        assert_eq!(e.source_str(), EVENT_SOURCE);
        assert_eq!(e.code, MODE_OBSTACLE_AVOIDANCE);
        assert_eq!(e.value, f64::from(MODE_PURE_PURSUIT));
        assert_eq!(o.reference.mode, MODE_OBSTACLE_AVOIDANCE);
    }

    #[test]
    fn the_same_inputs_give_bit_identical_outputs() {
        let sc = scenario();
        let a = fly(&sc, 3000);
        let b = fly(&sc, 3000);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(
                aviary_interfaces::zero_copy::as_bytes(&x.reference),
                aviary_interfaces::zero_copy::as_bytes(&y.reference)
            );
            assert_eq!(
                x.mode_switch
                    .map(|e| aviary_interfaces::zero_copy::as_bytes(&e).to_vec()),
                y.mode_switch
                    .map(|e| aviary_interfaces::zero_copy::as_bytes(&e).to_vec())
            );
        }
    }

    /// The seam moved the chapter-5 step behind [`crate::Strategy`]: the messages must
    /// be exactly what the planner step gives, built as the pre-seam node built them
    /// (the recordings of `reactive_ch5` do not change).
    #[test]
    fn the_outputs_are_the_planner_step_verbatim() {
        use crate::reactive_ch5::{step, Ch5State, ObstacleObservation, PlannerInput};
        use aviary_interfaces::math::Vec3;
        use aviary_interfaces::zero_copy::as_bytes;

        let sc = scenario();
        let sch = Schedule::new(&sc);
        let last = 9000;
        let outs = fly(&sc, last);
        let params = crate::strategies::ch5_params(&sc).expect("valid");
        let goal = Vec3::from(sc.vehicles[0].goal);
        let dt = sch.planning_period as f64 * sc.dt();
        let mut planner: Option<Ch5State> = None;
        let mut expected = Vec::new();
        for k in (0..=last).filter(|f| Schedule::due(sch.planning_period, *f)) {
            let s = state(&sc, k);
            let p = perception(&sc, Schedule::last_due(sch.camera_period(0), k));
            let pl = planner.get_or_insert_with(|| {
                Ch5State::new(s.position(), s.velocity(), goal, &params).expect("finite")
            });
            let obstacle = ObstacleObservation::from_perception(&p);
            let out = step(pl, &params, &PlannerInput { goal, dt, obstacle });
            let header = Header::new(0, k, s.header.stamp_ns, 0);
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
            let mode_switch = out.switch.map(|sw| {
                let text = format!(
                    "vehicle {}: {:?} -> {:?} ({:?}) at d = {:.3} m",
                    0, sw.from, sw.to, sw.reason, out.distance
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
            expected.push((reference, mode_switch));
        }
        assert_eq!(outs.len(), expected.len());
        assert!(outs.iter().any(|o| o.mode_switch.is_some()));
        for (o, (r, e)) in outs.iter().zip(&expected) {
            assert_eq!(as_bytes(&o.reference), as_bytes(r));
            assert_eq!(
                o.mode_switch.map(|e| as_bytes(&e).to_vec()),
                e.map(|e| as_bytes(&e).to_vec())
            );
        }
    }

    #[test]
    fn unknown_vehicles_and_bad_parameters_are_errors() {
        let sc = scenario();
        let mut node = PlanningNode::new(&sc).expect("valid strategy");
        let err = UnknownVehicle {
            vehicle: 1,
            vehicles: 1,
        };
        assert_eq!(node.push_state(1, state(&sc, 0)), Err(err));
        assert_eq!(
            node.next_output(1),
            Err(PlanningStepError::UnknownVehicle(err))
        );

        let bad = DEFAULT.replace("V_bar = 0.5", "V_bar = -1.0");
        let bad = Scenario::from_toml_str(&bad, "bad.toml").expect("the scenario layer accepts it");
        match PlanningNode::new(&bad) {
            Err(PlanningNodeError::Strategy(ScenarioError::Invalid { field, line, .. })) => {
                assert_eq!(field, "strategy.V_bar");
                let expected = DEFAULT
                    .lines()
                    .position(|l| l.starts_with("V_bar"))
                    .map(|i| i + 1);
                assert_eq!(line, expected);
            }
            other => panic!("{other:?}"),
        }
    }
}
