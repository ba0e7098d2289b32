//! aviary-sim: the lockstep simulator's pure parts (vehicle dynamics, world, sensors,
//! lockstep bookkeeping). The process wrapper lives in `src/main.rs`.
// Field docs carry units in brackets (`[m/s]`), which rustdoc would read as links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod dynamics;
pub mod lockstep;
pub mod scene;
pub mod vehicle;
pub mod world;
