//! Integration tests of aviary-sensing (one binary; modules under `cases/`).

mod cases;
