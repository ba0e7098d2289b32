#[cfg(feature = "bus")]
mod bus;
mod codegen;
mod scenario;
mod schema;
mod topics;
