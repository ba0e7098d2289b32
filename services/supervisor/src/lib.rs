//! aviary-supervisor: what the `aviary` command is made of — the recording summary and
//! success criteria (pure), and the process group it starts and watches.

pub mod attach;
pub mod consensus_group;
pub mod group;
pub mod in_process;
pub mod manifest;
pub mod recording;
pub mod recover;
pub mod replay;
pub mod report;
pub mod resim;
pub mod run;
pub mod scenario_check;
pub mod scenario_schema;
pub mod summary;
pub mod topic;
pub mod view;
