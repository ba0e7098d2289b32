#[cfg(feature = "bus")]
mod bus;
mod codegen;
mod geometry;
mod scenario;
mod scenario_bounds;
mod schema;
mod topics;
