//! Vehicle dynamics (pure): parameters, mixer, rigid-body model with rotor lag, RK4,
//! and the onboard attitude controller that turns a thrust/attitude setpoint into
//! rotor commands.
//!
//! ```text
//! AttitudeSetpoint ─▶ AttitudeController ─▶ rotor commands ─▶ step (RK4) ─▶ QuadrotorState
//!                         (geometric SO(3))     (mixer::allocate)
//! ```

pub mod attitude_controller;
pub mod integrator;
pub mod mixer;
pub mod nonholonomic3d;
pub mod nonholonomic_accel;
pub mod rigid_body;
pub mod rk4;
pub mod state;
pub mod unicycle;

pub use attitude_controller::{AttitudeController, AttitudeGains, AttitudeSetpoint};
/// The parameters live with the vehicle descriptions in `aviary_interfaces::vehicles`.
pub use aviary_interfaces::vehicles::{ParamsError, QuadrotorParams};
pub use rigid_body::{angular_acceleration, linear_acceleration, step, StepError};
pub use state::QuadrotorState;
