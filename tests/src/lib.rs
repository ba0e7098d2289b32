//! Aviary end-to-end tests. Everything lives in the `e2e` integration-test binary
//! (`tests/e2e/`), which launches the release binaries of the shared target directory:
//!
//! ```text
//! cargo build --release --workspace && cargo test --release -p aviary-tests
//! ```
//!
//! Layout: `e2e/main.rs` (modules), `e2e/support/` (launching a run under a watchdog,
//! reading the MCAP back, leak checks), one module per property, `data/` (bad-scenario
//! fixtures).
