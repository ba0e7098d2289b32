#[cfg(feature = "bus")]
mod bus;
mod codegen;
mod geometry;
mod scenario;
mod schema;
mod topics;
