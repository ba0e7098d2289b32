//! Aviary interfaces: math aliases, messages, schemas, topic names, scenario types and
//! (feature `bus`) the typed iceoryx2 bus.

#[cfg(feature = "bus")]
pub mod bus;
pub mod codegen;
pub mod decode;
pub mod geometry;
pub mod math;
pub mod msgs;
pub mod roles;
pub mod scenario;
pub mod schedule;
pub mod schema;
pub mod swarm_join;
pub mod topics;
pub mod vehicles;
pub mod zero_copy;

pub use nalgebra;
