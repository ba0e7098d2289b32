//! Integration tests of aviary-control (one test binary; modules below).

mod closed_loop;
