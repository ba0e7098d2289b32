//! Integration tests of the interfaces crate (one binary; modules under `cases/`).

mod cases;
