//! aviary-supervisor: what the `aviary` command is made of — the recording summary and
//! success criteria (pure), and the process group it starts and watches.

pub mod group;
pub mod summary;
