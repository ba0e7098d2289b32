//! Shared machinery of the end-to-end tests.

pub mod leftovers;
pub mod process;
pub mod recording;
pub mod scenarios;
pub mod scratch;
pub mod streams;

pub use leftovers::{assert_nothing_left, assert_run_left_nothing};
pub use process::{
    aviary, fixture, python, repo_root, run, shipped_scenario, spawned_pids, Running, ROLES,
};
pub use recording::Recording;
pub use scratch::Scratch;
