//! One simulated vehicle: its model (`[vehicles.model]`, [`crate::models`]), its
//! sensors (`[[vehicles.sensors]]`, [`crate::sensors`]), and the run's bookkeeping about
//! it (contacts, goal). A bad command is rejected by the model, never flown.

use aviary_interfaces::math::{Pose, Vec3};
use aviary_interfaces::msgs::{
    quat_to_array, AgentState, Header, State, NO_PROXIMITY, STATUS_COLLIDING, STATUS_GOAL_REACHED,
};
use aviary_interfaces::scenario::{Scenario, ScenarioError};
use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::models::{self, CommandError, ModelStepError, VehicleModel};
use crate::sensors::{Sensor, SensorError, SensorFactory};
use crate::world::World;

/// A vehicle could not be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum VehicleError {
    #[error("vehicle `{name}`: {source}")]
    Sensor { name: String, source: SensorError },
    #[error(transparent)]
    Config(#[from] ScenarioError),
}

/// A simulated vehicle.
pub struct SimVehicle {
    pub index: u32,
    pub name: String,
    pub model: Box<dyn VehicleModel>,
    /// In the order of `[[vehicles.sensors]]`; their points form one cloud.
    pub sensors: Vec<Box<dyn Sensor>>,
    pub goal: Vec3,
    pub rng: Pcg64,
    /// Currently touching an obstacle.
    pub colliding: bool,
    /// Frame at which the goal was first reached.
    pub goal_reached_at: Option<u64>,
    /// Latest clearance (centre to nearest obstacle surface) [m].
    pub clearance: f64,
    /// Latest nearest obstacle surface point, world ENU (with `clearance`).
    pub nearest_point: Option<Vec3>,
}

impl SimVehicle {
    /// Vehicle `index` of `sc` at its start (a quadrotor hovering), seeded from the
    /// scenario seed and its index.
    pub fn new(
        index: u32,
        sc: &Scenario,
        world: &World,
        factory: &mut SensorFactory,
    ) -> Result<Self, VehicleError> {
        let v = index as usize;
        let cfg = &sc.vehicles[v];
        let model = models::build(sc, v)?;
        let sensors = sc
            .sensors(v)?
            .iter()
            .map(|s| factory.build(world, s))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|source| VehicleError::Sensor {
                name: cfg.name.clone(),
                source,
            })?;
        Ok(Self::from_parts(
            index,
            &cfg.name,
            model,
            sensors,
            Vec3::from(cfg.goal),
            sc.seed,
        ))
    }

    /// A vehicle of a built model and sensors; its noise stream is seeded from `seed`
    /// and `index`.
    pub fn from_parts(
        index: u32,
        name: &str,
        model: Box<dyn VehicleModel>,
        sensors: Vec<Box<dyn Sensor>>,
        goal: Vec3,
        seed: u64,
    ) -> Self {
        SimVehicle {
            index,
            name: name.to_string(),
            model,
            sensors,
            goal,
            // Distinct, reproducible stream per vehicle.
            rng: Pcg64::seed_from_u64(
                seed ^ (u64::from(index) + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15),
            ),
            colliding: false,
            goal_reached_at: None,
            clearance: f64::INFINITY,
            nearest_point: None,
        }
    }

    /// Checks a command (the model's command message) and makes it the held input.
    pub fn apply_command(&mut self, cmd: &dyn std::any::Any) -> Result<(), CommandError> {
        self.model.apply(cmd)
    }

    /// One physics step of the model.
    pub fn step(&mut self, dt: f64) -> Result<(), ModelStepError> {
        self.model.step(dt)
    }

    /// Position [m], world ENU.
    pub fn position(&self) -> Vec3 {
        self.model.position()
    }

    /// Body (= sensor) pose, body → world.
    pub fn pose(&self) -> Pose {
        let k = self.model.kinematics();
        Pose::from_parts(k.position.into(), k.attitude)
    }

    /// One sample of every sensor (sensor frame points, in list order).
    pub fn capture(&mut self, world: &World, out: &mut Vec<[f32; 3]>) {
        let pose = self.pose();
        for s in self.sensors.iter_mut() {
            s.capture(world, &pose, &mut self.rng, out);
        }
    }

    /// Updates clearance and collision state; returns true when a contact starts.
    pub fn update_contact(&mut self, world: &World) -> bool {
        let nearest = world.nearest(self.position());
        self.clearance = nearest.as_ref().map_or(f64::INFINITY, |n| n.distance);
        self.nearest_point = nearest.map(|n| n.point);
        let touching = self.clearance <= self.model.radius();
        let started = touching && !self.colliding;
        self.colliding = touching;
        started
    }

    /// The state message of frame `frame`.
    pub fn state_message(&self, frame: u64, stamp_ns: u64) -> State {
        let k = self.model.kinematics();
        let mut status = 0;
        if self.colliding {
            status |= STATUS_COLLIDING;
        }
        if self.goal_reached_at.is_some() {
            status |= STATUS_GOAL_REACHED;
        }
        State {
            header: Header::new(self.index, frame, stamp_ns, 0),
            position: k.position.into(),
            velocity: k.velocity.into(),
            acceleration: k.acceleration.into(),
            attitude: quat_to_array(&k.attitude),
            angular_velocity: k.angular_velocity.into(),
            rotor_speeds: k.rotor_speeds,
            clearance: self.clearance,
            status,
            pad: 0,
        }
    }

    /// The swarm state element of this agent; its proximity sensor reports the
    /// nearest obstacle point within `proximity_range` [m].
    pub fn agent_state(&self, proximity_range: f64) -> AgentState {
        let k = self.model.kinematics();
        let c = self.model.agent_coordinates();
        let mut status = 0;
        if self.colliding {
            status |= STATUS_COLLIDING;
        }
        if self.goal_reached_at.is_some() {
            status |= STATUS_GOAL_REACHED;
        }
        let (proximity_point, proximity_distance) = match self.nearest_point {
            Some(p) if self.clearance <= proximity_range => (p.into(), self.clearance),
            _ => ([0.0; 3], NO_PROXIMITY),
        };
        AgentState {
            position: k.position.into(),
            velocity: k.velocity.into(),
            attitude: quat_to_array(&k.attitude),
            speed: c.speed,
            angles: c.angles,
            angle_rates: c.angle_rates,
            clearance: self.clearance,
            proximity_point,
            proximity_distance,
            vehicle: self.index,
            status,
        }
    }

    /// Whether the model's state is finite.
    pub fn is_finite(&self) -> bool {
        self.model.is_finite()
    }
}
