#[cfg(feature = "bus")]
mod bus;
mod scenario;
mod schema;
