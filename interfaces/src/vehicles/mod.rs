//! What a vehicle is, as data: physical parameters and their cited presets. The
//! simulator integrates them and the controllers read their limits (mass, thrust), so
//! they live below both; neither depends on the other for them.

mod quadrotor;
pub mod sensors;

pub use quadrotor::{ParamsError, QuadrotorParams};

use crate::scenario::Preset;

/// `kind` of the rigid-body quadrotor (thesis ch5, ch7), flown through a controller.
pub const QUADROTOR: &str = "quadrotor";
/// `kind` of the 3D nonholonomic kinematic model (thesis ch4 eq. `equ:ch4:model3D`).
pub const NONHOLONOMIC3D: &str = "nonholonomic3d";
/// `kind` of the planar unicycle (thesis ch3).
pub const UNICYCLE: &str = "unicycle";
/// `kind` of the single integrator (thesis ch9).
pub const INTEGRATOR: &str = "integrator";
/// `[vehicles.model] kind` of the second-order nonholonomic model of thesis ch8.
pub const NONHOLONOMIC_ACCEL: &str = "nonholonomic_accel";

/// The physical parameters of a scenario's quadrotor preset.
pub fn preset_params(p: Preset) -> QuadrotorParams {
    match p {
        Preset::Crazyflie => QuadrotorParams::crazyflie(),
        Preset::Research1kg => QuadrotorParams::research_1kg(),
    }
}
