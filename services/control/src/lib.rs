//! aviary-control: pure algorithms (no IPC).
//!
//! The thesis' trajectory-tracking controller: a sliding-mode law on the
//! differentially flat quadrotor model (thesis ch7 §Control, ch5 §Control) that turns
//! a reference (position, velocity, acceleration, yaw) and the vehicle's kinematics
//! into a collective thrust and a desired attitude for the onboard attitude loop.
//!
//! ```text
//! src/
//!   smc_params.rs    SmcParams (gains K₁, K₂, μ, limits), validate()
//!   controllers.rs   the `[control] kind` registry; SmcGains, the `smc_flatness` table
//!   kinematics.rs    VehicleKinematics, ReferencePoint (the inputs)
//!   smc_flatness.rs  step(): σ, a_cmd, thrust, R_des  (ControlOutput)
//!   flatness.rs      a_cmd + ψ_r → z_B,des → R_des
//!   node.rs          ControlNode: a scenario's control role per frame (state +
//!                    reference in, AttitudeThrust out), no IPC
//! tests/             closed loop with the aviary-sim dynamics
//! ```

pub mod controllers;
pub mod flatness;
pub mod kinematics;
pub mod node;
pub mod smc_flatness;
pub mod smc_params;

pub use kinematics::{ReferencePoint, VehicleKinematics};
pub use node::{ControlNode, ControlNodeError};
pub use smc_flatness::{step, ControlOutput};
pub use smc_params::{SmcParams, SmcParamsError};
