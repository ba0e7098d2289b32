//! End-to-end tests: each launches the real `aviary run` process group (release
//! binaries of the shared target directory) in its own run namespace and checks exit
//! code, output, the MCAP recording and that nothing is left behind.
//!
//! Build first: `cargo build --release --workspace`, then
//! `cargo test --release -p aviary-tests`.

mod support;

mod attach;
mod bad_scenarios;
mod ch4_ellipsoids;
mod ch5_cases;
mod ch5_flank;
mod crash_safe;
mod determinism;
mod flocking;
mod foxglove_channels;
mod handover;
mod in_process;
mod kill_child;
mod late_process;
mod live_tools;
mod live_view;
mod no_avoidance;
mod replay_errors;
mod report;
mod resim;
mod resim_ch4;
mod resim_swarm;
mod run_names;
mod stop_continue;
mod two_vehicles;
