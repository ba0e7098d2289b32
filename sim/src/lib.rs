//! aviary-sim: the lockstep simulator's pure parts (vehicle dynamics, world, sensors,
//! lockstep bookkeeping). The process wrapper lives in `src/main.rs` and
//! `src/process/`.
// Field docs carry units in brackets (`[m/s]`), which rustdoc would read as links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod contact_pairs;
pub mod dynamics;
pub mod frame_events;
pub mod frame_timing;
pub mod lockstep;
pub mod models;
pub mod recorder_lag;
pub mod run_end;
pub mod scene;
pub mod sensors;
pub mod vehicle;
pub mod world;
