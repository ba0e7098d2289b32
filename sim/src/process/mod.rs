//! The IPC wiring of the sim process, around the pure bookkeeping of the library
//! (`frame_events`, `frame_timing`, `recorder_lag`, `run_end`, `lockstep`).

pub mod finish;
pub mod frame_loop;
pub mod lockstep_wait;
pub mod ports;
pub mod start;
