//! aviary-sim: the lockstep simulator's pure parts (vehicle dynamics, world, sensors).
//! The process wrapper lives in `src/main.rs`.

pub mod dynamics;
pub mod world;
