//! Messages: one file per type. Every message starts with a [`Header`] (`vehicle`,
//! `frame`, `stamp_ns`, `seq`) and is `#[repr(C)]`, padding-free and `ZeroCopySend`.

mod acceleration_command;
mod ack;
mod agent_state;
mod avoidance;
mod beacon;
mod clock;
mod cloud;
mod command;
mod consensus_stats;
mod event;
mod flocking_state;
mod header;
mod obstacles;
mod perception;
mod planar_steering;
mod reference;
mod state;
mod steering;
mod swarm;
mod velocity_command;

pub use acceleration_command::AccelerationCommand;
pub use ack::{Ack, RunStats};
pub use agent_state::{AgentState, NO_PROXIMITY};
pub use avoidance::AvoidanceState;
pub use beacon::{Beacon, BEACON_AT_GOAL, BEACON_NEAR_OBSTACLE};
pub use clock::{Clock, CLOCK_FINAL};
pub use cloud::{CloudHeader, Point};
pub use command::AttitudeThrust;
pub use consensus_stats::ConsensusStats;
pub use event::{event_kind, Event, EVENT_SOURCE_LEN, EVENT_TEXT_LEN};
pub use flocking_state::FlockingState;
pub use header::{frame_id, Header, Stamped, RUN_LEVEL};
pub use obstacles::{FittedEllipsoid, Obstacles, MAX_OBSTACLES, OBSTACLES_HEADING_INTERSECTS};
pub use perception::Perception;
pub use planar_steering::PlanarSteering;
pub use reference::{TrajectoryReference, MODE_OBSTACLE_AVOIDANCE, MODE_PURE_PURSUIT};
pub use state::{quat_to_array, State, STATUS_COLLIDING, STATUS_GOAL_REACHED};
pub use steering::SteeringCommand;
pub use swarm::SwarmHeader;
pub use velocity_command::VelocityCommand;

use crate::schema::{MessageSchema, Schema};

/// Schemas of every message type (for `aviary interfaces`, the recorder, replay).
pub fn all_schemas() -> Vec<&'static MessageSchema> {
    vec![
        Header::schema(),
        Clock::schema(),
        State::schema(),
        Point::schema(),
        CloudHeader::schema(),
        Perception::schema(),
        TrajectoryReference::schema(),
        AttitudeThrust::schema(),
        SteeringCommand::schema(),
        PlanarSteering::schema(),
        VelocityCommand::schema(),
        FittedEllipsoid::schema(),
        Obstacles::schema(),
        AvoidanceState::schema(),
        Event::schema(),
        Ack::schema(),
        RunStats::schema(),
        SwarmHeader::schema(),
        AgentState::schema(),
        Beacon::schema(),
        AccelerationCommand::schema(),
        FlockingState::schema(),
        ConsensusStats::schema(),
    ]
}
