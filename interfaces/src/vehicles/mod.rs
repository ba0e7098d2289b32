//! What a vehicle is, as data: physical parameters and their cited presets. The
//! simulator integrates them and the controllers read their limits (mass, thrust), so
//! they live below both; neither depends on the other for them.

mod quadrotor;

pub use quadrotor::{ParamsError, QuadrotorParams};

use crate::scenario::Preset;

/// The physical parameters of a scenario's quadrotor preset.
pub fn preset_params(p: Preset) -> QuadrotorParams {
    match p {
        Preset::Crazyflie => QuadrotorParams::crazyflie(),
        Preset::Research1kg => QuadrotorParams::research_1kg(),
    }
}
