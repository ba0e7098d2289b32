//! The agents of one consensus process and the guarantee that each sees only its own
//! state and the beacons the radio delivered to it.
//!
//! # Why agent `i` cannot read agent `j`'s state
//!
//! The requirement is structural, not a convention:
//!
//! 1. An [`Agent`] owns only its own memory (its vehicle index and the law's
//!    [`FlockingMemory`]); it holds no reference, shared pointer or handle to the
//!    host, the radio or another agent, and the crate has no global state.
//! 2. [`Agent::step`] receives exactly: the shared, constant [`FlockingParams`], the
//!    agent's own [`AgentState`] (checked to carry the agent's own index), a
//!    [`Delivered`] (checked to be addressed to this agent), and `dt`. Nothing else can
//!    reach it.
//! 3. [`Delivered`] lives in [`crate::radio`] with private fields and no public
//!    constructor: only [`Radio::deliver`] makes one, applying the delivery rule (range
//!    at transmission, loss, delay). Code outside `radio.rs` — this module, the law, a
//!    process wrapper — cannot build one from arbitrary beacons (the `compile_fail`
//!    doc test on [`Delivered`] proves it), and its contents are [`Beacon`]s only.
//! 4. [`AgentHost::step`] hands `all_beacons` to its [`Radio`] and nothing else; it
//!    passes agent `k` only `own_states[k]` and `radio.deliver(first + k)`. The law
//!    itself ([`crate::flocking_law`]) is a pure function of its arguments.
//!
//! So the only path from agent `j`'s state to agent `i`'s command is: `j`'s own
//! [`Agent::beacon`] → the joined beacon set → [`Radio`] → a [`Delivered`] for `i`.
//!
//! # Grouping does not change the outcome
//!
//! A host serves the contiguous range `[first, first + count)` of `n` agents. Every
//! host gets the same joined beacon set, so every host's radio holds the same ring;
//! delivery to `i` is a pure function of that ring, `i` and the seed (counter-based
//! loss, sorted output), and each agent's step depends only on its own memory and
//! inputs. Commands are therefore bit-identical for any split of `[0, n)` into hosts
//! (tested below over a closed loop with loss and delay).

use aviary_interfaces::msgs::{
    AccelerationCommand, AgentState, Beacon, FlockingState, BEACON_AT_GOAL, BEACON_NEAR_OBSTACLE,
};
use aviary_interfaces::scenario::FieldError;

use crate::flocking_law::{flocking_step, FlockingMemory, FlockingStepError};
use crate::flocking_params::{FlockingParams, Neighbours};
use crate::orientation::direction;
use crate::radio::{Delivered, Radio, RadioConfig, RadioPushError};

/// Why [`Agent::step`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AgentStepError {
    /// The state given as the agent's own is another vehicle's.
    #[error("agent {agent} was given the state of vehicle {state}")]
    NotOwnState {
        /// The agent's index.
        agent: u32,
        /// The state's vehicle.
        state: u32,
    },
    /// The delivered beacons are addressed to another agent.
    #[error("agent {agent} was given the beacons delivered to {receiver}")]
    NotOwnDelivery {
        /// The agent's index.
        agent: u32,
        /// The receiver the beacons were delivered to.
        receiver: u32,
    },
    /// The law refused the inputs.
    #[error(transparent)]
    Law(#[from] FlockingStepError),
}

/// One agent: its index and the law's memory, nothing else.
#[derive(Debug, Clone, PartialEq)]
pub struct Agent {
    vehicle: u32,
    memory: FlockingMemory,
}

impl Agent {
    /// A fresh agent of index `vehicle` (empty `Θ_f` history).
    pub fn new(vehicle: u32) -> Self {
        Self {
            vehicle,
            memory: FlockingMemory::default(),
        }
    }

    /// The agent's vehicle index.
    pub fn vehicle(&self) -> u32 {
        self.vehicle
    }

    /// What the agent broadcasts about itself (`own` is its own state): position,
    /// velocity `v r(Θ)`, heading `r(Θ)` (in the workspace's `dims`), and the flags
    /// `BEACON_AT_GOAL` (`‖q − q_G‖ ≤ R_G`) and `BEACON_NEAR_OBSTACLE` (its proximity
    /// reading is within the critical distance `C`).
    pub fn beacon(params: &FlockingParams, own: &AgentState) -> Beacon {
        let heading = direction(own.angles, params.dims());
        let at_goal = (own.position() - aviary_interfaces::math::Vec3::from(params.goal_center))
            .norm()
            <= params.goal_radius;
        let near_obstacle = own.proximity_distance <= params.c;
        Beacon {
            vehicle: own.vehicle,
            flags: if at_goal { BEACON_AT_GOAL } else { 0 }
                | if near_obstacle {
                    BEACON_NEAR_OBSTACLE
                } else {
                    0
                },
            position: own.position,
            velocity: (heading * own.speed).into(),
            heading: heading.into(),
        }
    }

    /// One law step from the agent's own state and the beacons delivered to it (its
    /// `N_i` is all of them or, for `nearest = k`, the `k` nearest to its position).
    pub fn step(
        &mut self,
        params: &FlockingParams,
        own: &AgentState,
        delivered: Delivered<'_>,
        dt: f64,
    ) -> Result<(AccelerationCommand, FlockingState), AgentStepError> {
        if own.vehicle != self.vehicle {
            return Err(AgentStepError::NotOwnState {
                agent: self.vehicle,
                state: own.vehicle,
            });
        }
        if delivered.receiver() != self.vehicle {
            return Err(AgentStepError::NotOwnDelivery {
                agent: self.vehicle,
                receiver: delivered.receiver(),
            });
        }
        let delivered = match params.neighbours {
            Neighbours::Nearest(k) => delivered.nearest(own.position(), k as usize),
            Neighbours::All => delivered,
        };
        let neighbours: Vec<_> = delivered.beacons().iter().map(|b| b.position()).collect();
        Ok(flocking_step(
            params,
            &mut self.memory,
            own,
            &neighbours,
            dt,
        )?)
    }
}

/// Why [`AgentHost::new`] refused its configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HostCreateError {
    /// `[first, first + count)` does not fit in `[0, total)`, or is empty.
    #[error("agents [{first}, {first} + {count}) are not a non-empty part of [0, {total})")]
    BadRange {
        /// First hosted index.
        first: u32,
        /// Hosted agents.
        count: u32,
        /// Agents of the run.
        total: u32,
    },
    /// The law's parameters are invalid.
    #[error("strategy: {0}")]
    Params(FieldError),
    /// The radio's configuration is invalid.
    #[error("radio: {0}")]
    Radio(FieldError),
}

/// Why [`AgentHost::beacons`] or [`AgentHost::step`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HostStepError {
    /// `own_states` is not the hosted range.
    #[error("own_states: expected {expected} states of vehicles {first}.., got {got}")]
    OwnStatesLength {
        /// First hosted index.
        first: u32,
        /// Hosted agents.
        expected: usize,
        /// States given.
        got: usize,
    },
    /// `own_states[index]` is not of vehicle `first + index`.
    #[error("own_states[{index}] is of vehicle {vehicle}, expected {expected}")]
    OwnStateVehicle {
        /// Index in `own_states`.
        index: usize,
        /// The state's vehicle.
        vehicle: u32,
        /// The hosted vehicle at that index.
        expected: u32,
    },
    /// `all_beacons` does not have one beacon per agent of the run.
    #[error("all_beacons: expected {expected}, got {got}")]
    BeaconsLength {
        /// Agents of the run.
        expected: usize,
        /// Beacons given.
        got: usize,
    },
    /// The radio refused the beacon set.
    #[error(transparent)]
    Radio(#[from] RadioPushError),
    /// An agent's step failed.
    #[error("vehicle {vehicle}: {source}")]
    Agent {
        /// The failing agent.
        vehicle: u32,
        /// Why it failed.
        #[source]
        source: AgentStepError,
    },
}

/// The agents `[first, first + count)` of a run of `total`, hosted by one process, with
/// their radio and the law's parameters.
#[derive(Debug)]
pub struct AgentHost {
    first: u32,
    total: u32,
    agents: Vec<Agent>,
    radio: Radio,
    params: FlockingParams,
}

impl AgentHost {
    /// A host of agents `[first, first + count)` out of `total`, validating `params`
    /// and `radio`.
    pub fn new(
        first: u32,
        count: u32,
        total: u32,
        params: FlockingParams,
        radio: RadioConfig,
    ) -> Result<Self, HostCreateError> {
        if count == 0 || first.checked_add(count).is_none_or(|end| end > total) {
            return Err(HostCreateError::BadRange {
                first,
                count,
                total,
            });
        }
        params.validate().map_err(HostCreateError::Params)?;
        let radio = Radio::new(radio).map_err(HostCreateError::Radio)?;
        Ok(Self {
            first,
            total,
            agents: (first..first + count).map(Agent::new).collect(),
            radio,
            params,
        })
    }

    /// First hosted vehicle index.
    pub fn first(&self) -> u32 {
        self.first
    }

    /// Number of hosted agents.
    pub fn count(&self) -> u32 {
        self.agents.len() as u32
    }

    /// Agents of the run.
    pub fn total(&self) -> u32 {
        self.total
    }

    /// The law's parameters.
    pub fn params(&self) -> &FlockingParams {
        &self.params
    }

    fn check_own(&self, own_states: &[AgentState]) -> Result<(), HostStepError> {
        if own_states.len() != self.agents.len() {
            return Err(HostStepError::OwnStatesLength {
                first: self.first,
                expected: self.agents.len(),
                got: own_states.len(),
            });
        }
        for (index, (s, a)) in own_states.iter().zip(&self.agents).enumerate() {
            if s.vehicle != a.vehicle {
                return Err(HostStepError::OwnStateVehicle {
                    index,
                    vehicle: s.vehicle,
                    expected: a.vehicle,
                });
            }
        }
        Ok(())
    }

    /// The hosted agents' beacons (to publish), from their own states (`own_states[k]`
    /// of vehicle `first + k`).
    pub fn beacons(&self, own_states: &[AgentState]) -> Result<Vec<Beacon>, HostStepError> {
        self.check_own(own_states)?;
        Ok(own_states
            .iter()
            .map(|s| Agent::beacon(&self.params, s))
            .collect())
    }

    /// One consensus step `step_index` (increasing): records the joined beacon set of
    /// the run (`all_beacons[j]` of vehicle `j`, `total` of them) in the radio, then
    /// steps each hosted agent on its own state and its delivered beacons. Returns the
    /// hosted agents' commands and law records, in vehicle order.
    pub fn step(
        &mut self,
        step_index: u64,
        own_states: &[AgentState],
        all_beacons: &[Beacon],
        dt: f64,
    ) -> Result<(Vec<AccelerationCommand>, Vec<FlockingState>), HostStepError> {
        self.check_own(own_states)?;
        if all_beacons.len() != self.total as usize {
            return Err(HostStepError::BeaconsLength {
                expected: self.total as usize,
                got: all_beacons.len(),
            });
        }
        self.radio.push(step_index, all_beacons)?;
        let mut commands = Vec::with_capacity(self.agents.len());
        let mut records = Vec::with_capacity(self.agents.len());
        for (agent, own) in self.agents.iter_mut().zip(own_states) {
            // The agent narrows to its `nearest = k` itself; the radio can skip
            // collecting what that would drop (the same beacons either way).
            let delivered = match self.params.neighbours {
                Neighbours::Nearest(k) => {
                    self.radio
                        .deliver_nearest(agent.vehicle(), own.position(), k as usize)
                }
                Neighbours::All => self.radio.deliver(agent.vehicle()),
            };
            let (command, record) =
                agent
                    .step(&self.params, own, delivered, dt)
                    .map_err(|source| HostStepError::Agent {
                        vehicle: agent.vehicle(),
                        source,
                    })?;
            commands.push(command);
            records.push(record);
        }
        Ok((commands, records))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_model::{initial_states, integrate};
    use aviary_interfaces::msgs::NO_PROXIMITY;

    /// Runs `steps` steps of the closed loop with the agents split into hosts of the
    /// given sizes; returns every command of every step.
    fn run_split(
        sizes: &[u32],
        steps: u64,
        params: FlockingParams,
        radio: RadioConfig,
    ) -> Vec<Vec<AccelerationCommand>> {
        let n: u32 = sizes.iter().sum();
        let mut hosts = Vec::new();
        let mut first = 0;
        for &count in sizes {
            hosts.push(AgentHost::new(first, count, n, params, radio).expect("host"));
            first += count;
        }
        let mut states = initial_states(n as usize, 11, [0.0; 3], [20.0; 3], 2.0);
        let dt = 0.1;
        let mut history = Vec::new();
        for k in 0..steps {
            let mut beacons = Vec::new();
            for h in &hosts {
                let range = h.first() as usize..(h.first() + h.count()) as usize;
                beacons.extend(h.beacons(&states[range]).expect("beacons"));
            }
            let mut commands = Vec::new();
            for h in &mut hosts {
                let range = h.first() as usize..(h.first() + h.count()) as usize;
                let (c, _) = h.step(k, &states[range], &beacons, dt).expect("step");
                commands.extend(c);
            }
            for (s, c) in states.iter_mut().zip(&commands) {
                integrate(s, c, dt, params.dims());
            }
            history.push(commands);
        }
        history
    }

    #[test]
    fn commands_are_bit_identical_for_any_grouping() {
        let params = FlockingParams {
            neighbours: Neighbours::Nearest(3),
            ..FlockingParams::default()
        };
        let radio = RadioConfig {
            range: 12.0,
            loss: 0.1,
            delay_frames: 2,
            seed: 99,
        };
        let n = 13;
        let steps = 300;
        let reference = run_split(&[n], steps, params, radio);
        for sizes in [
            vec![1; n as usize],
            vec![4, 4, 4, 1],
            vec![2, 7, 1, 3],
            vec![12, 1],
        ] {
            let other = run_split(&sizes, steps, params, radio);
            for (k, (a, b)) in reference.iter().zip(&other).enumerate() {
                for (ca, cb) in a.iter().zip(b) {
                    assert_eq!(
                        ca.acceleration.to_bits(),
                        cb.acceleration.to_bits(),
                        "step {k} {sizes:?}"
                    );
                    assert_eq!(
                        ca.angular_acceleration.map(f64::to_bits),
                        cb.angular_acceleration.map(f64::to_bits)
                    );
                }
            }
        }
        // The loop did something: the agents interacted (not all commands alike).
        assert!(reference
            .last()
            .expect("steps")
            .iter()
            .any(|c| c.acceleration != reference[0][0].acceleration));
    }

    #[test]
    fn agents_refuse_other_agents_data() {
        let params = FlockingParams::default();
        let mut radio = Radio::new(RadioConfig::default()).expect("radio");
        let states = initial_states(3, 1, [0.0; 3], [5.0; 3], 1.0);
        let beacons: Vec<Beacon> = states.iter().map(|s| Agent::beacon(&params, s)).collect();
        radio.push(0, &beacons).expect("push");
        let mut agent = Agent::new(0);
        assert!(matches!(
            agent.step(&params, &states[1], radio.deliver(0), 0.1),
            Err(AgentStepError::NotOwnState { agent: 0, state: 1 })
        ));
        assert!(matches!(
            agent.step(&params, &states[0], radio.deliver(2), 0.1),
            Err(AgentStepError::NotOwnDelivery {
                agent: 0,
                receiver: 2
            })
        ));
        let (_, record) = agent
            .step(&params, &states[0], radio.deliver(0), 0.1)
            .expect("step");
        assert_eq!(record.neighbours, 2);
    }

    #[test]
    fn host_checks_its_inputs() {
        let params = FlockingParams::default();
        let radio = RadioConfig::default();
        assert!(matches!(
            AgentHost::new(3, 2, 4, params, radio),
            Err(HostCreateError::BadRange { .. })
        ));
        assert!(matches!(
            AgentHost::new(0, 0, 4, params, radio),
            Err(HostCreateError::BadRange { .. })
        ));
        assert!(matches!(
            AgentHost::new(u32::MAX, 2, 4, params, radio),
            Err(HostCreateError::BadRange { .. })
        ));
        let bad = FlockingParams {
            k_v: -1.0,
            ..params
        };
        assert!(matches!(
            AgentHost::new(0, 1, 4, bad, radio),
            Err(HostCreateError::Params(_))
        ));
        let bad_radio = RadioConfig { loss: 2.0, ..radio };
        assert!(matches!(
            AgentHost::new(0, 1, 4, params, bad_radio),
            Err(HostCreateError::Radio(_))
        ));
        let mut host = AgentHost::new(1, 2, 4, params, radio).expect("host");
        let states = initial_states(4, 2, [0.0; 3], [10.0; 3], 1.0);
        let beacons: Vec<Beacon> = states.iter().map(|s| Agent::beacon(&params, s)).collect();
        assert!(matches!(
            host.step(0, &states[0..2], &beacons, 0.1),
            Err(HostStepError::OwnStateVehicle { .. })
        ));
        assert!(matches!(
            host.step(0, &states[1..2], &beacons, 0.1),
            Err(HostStepError::OwnStatesLength { .. })
        ));
        assert!(matches!(
            host.step(0, &states[1..3], &beacons[..3], 0.1),
            Err(HostStepError::BeaconsLength { .. })
        ));
        let mut nan = states.clone();
        nan[2].speed = f64::NAN;
        assert!(matches!(
            host.step(0, &nan[1..3], &beacons, 0.1),
            Err(HostStepError::Agent { vehicle: 2, .. })
        ));
        let (c, f) = host.step(1, &states[1..3], &beacons, 0.1).expect("step");
        assert_eq!((c[0].vehicle, c[1].vehicle, f[1].vehicle), (1, 2, 2));
        assert!(matches!(
            host.step(1, &states[1..3], &beacons, 0.1),
            Err(HostStepError::Radio(_))
        ));
    }

    #[test]
    fn beacons_carry_the_own_state_and_flags() {
        let params = FlockingParams::default();
        let mut s = AgentState {
            vehicle: 7,
            position: params.goal_center,
            speed: 2.0,
            angles: [0.0, std::f64::consts::FRAC_PI_2],
            proximity_distance: NO_PROXIMITY,
            ..AgentState::default()
        };
        let b = Agent::beacon(&params, &s);
        assert_eq!(
            (b.vehicle, b.flags, b.position),
            (7, BEACON_AT_GOAL, s.position)
        );
        assert!((b.velocity[1] - 2.0).abs() < 1e-15 && b.heading[0].abs() < 1e-15);
        s.position = [0.0; 3];
        s.proximity_distance = 3.0;
        assert_eq!(Agent::beacon(&params, &s).flags, BEACON_NEAR_OBSTACLE);
    }
}
