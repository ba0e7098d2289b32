//! The live view's pure parts: which channels it advertises for the raw topics
//! ([`raw_channels`]) and how it counts the messages it had to skip to keep up
//! ([`drops`]). The process (`main.rs`) subscribes to the
//! run's topics and serves them over the Foxglove WebSocket protocol.

pub mod drops;
pub mod raw_channels;
