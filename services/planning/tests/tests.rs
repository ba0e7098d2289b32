//! Integration tests of aviary-planning (one binary; modules under `cases/`).

mod cases;
