//! Recorder acknowledgements and end-of-run statistics.

use super::Header;
use crate::zero_copy::*;

crate::message! {
    /// The recorder has written everything it received up to and including clock frame
    /// `header.frame`. The sim never runs more than the scenario's lag bound ahead of it.
    /// Publisher: recorder. Consumer: sim.
    #[type_name = "aviary::Ack"]
    pub struct Ack {
        [""] pub header: Header,
        /// Messages written so far.
        [""] pub messages: u64,
        /// Payload bytes written so far.
        ["B"] pub bytes: u64,
    }
}
crate::impl_stamped!(Ack);

crate::message! {
    /// Lockstep statistics of a finished run. Publisher: sim (once, at the end).
    /// Consumers: recorder, supervisor (summary).
    #[type_name = "aviary::RunStats"]
    pub struct RunStats {
        [""] pub header: Header,
        /// Frames simulated.
        [""] pub frames: u64,
        /// Wall time of the lockstep loop.
        ["ns"] pub wall_ns: u64,
        /// Simulated time.
        ["ns"] pub sim_ns: u64,
        /// Wall time spent integrating dynamics (all vehicles).
        ["ns"] pub physics_ns: u64,
        /// Wall time spent ray casting.
        ["ns"] pub camera_ns: u64,
        /// Wall time spent publishing (loan, copy, send, notify).
        ["ns"] pub publish_ns: u64,
        /// Wall time spent blocked waiting for due outputs of other processes.
        ["ns"] pub wait_ns: u64,
        /// Frames on which the sim waited for commands (control frames).
        [""] pub sync_frames: u64,
        /// Median wall time of one sync frame's round trip (publish → commands back).
        ["ns"] pub sync_p50_ns: u64,
        /// 99th percentile of the same.
        ["ns"] pub sync_p99_ns: u64,
    }
}
crate::impl_stamped!(RunStats);
