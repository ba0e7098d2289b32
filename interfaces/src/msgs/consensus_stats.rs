//! Where a consensus process's time goes, cumulative over the run.

use super::Header;
use crate::zero_copy::*;

crate::message! {
    /// One consensus process's cumulative timing, published after each consensus step
    /// (so the recording's last one covers the whole run). The four durations split
    /// the process's part of every step; their sum over the frames served is its busy
    /// time. Publisher: each consensus process (`swarm/consensus_stats`). Consumers:
    /// recorder, supervisor summary, `aviary-bench swarm`.
    #[type_name = "aviary::ConsensusStats"]
    pub struct ConsensusStats {
        /// `frame`: the last consensus frame served; `vehicle`: `RUN_LEVEL`.
        [""] pub header: Header,
        /// Consensus steps served.
        [""] pub steps: u64,
        /// States in → the hosted agents' beacons published (`on_states` + send).
        ["ns"] pub beacons_ns: u64,
        /// Own beacons published → every process's part of the step joined: the
        /// beacon fan-out as this process sees it (waiting for other processes
        /// included).
        ["ns"] pub fanout_ns: u64,
        /// The hosted agents' steps: the radio (range, loss, delay) and the law.
        ["ns"] pub law_ns: u64,
        /// Law records and commands published.
        ["ns"] pub publish_ns: u64,
        /// The process's index (`--group`).
        [""] pub group: u32,
        /// First hosted agent.
        [""] pub first: u32,
        /// Hosted agents.
        [""] pub count: u32,
        [""] pub pad: u32,
    }
}
crate::impl_stamped!(ConsensusStats);
