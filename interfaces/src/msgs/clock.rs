//! Lockstep clock.

use super::Header;
use crate::zero_copy::*;

/// `Clock::flags` bit: this is the run's final frame; every process finishes and exits.
pub const CLOCK_FINAL: u32 = 1;

crate::message! {
    /// The simulator's lockstep clock, published on every frame where anything is due.
    /// Publisher: sim. Consumers: every service, the recorder (acknowledges it), tools.
    #[type_name = "aviary::Clock"]
    pub struct Clock {
        ["" ] pub header: Header,
        /// Physics step (frame length).
        ["ns"] pub dt_ns: u64,
        /// Last frame of the run (duration / dt).
        [""] pub final_frame: u64,
        /// Bit set: `CLOCK_FINAL`.
        [""] pub flags: u32,
        [""] pub pad: u32,
    }
}
crate::impl_stamped!(Clock);

impl Clock {
    /// True on the run's final frame.
    pub fn is_final(&self) -> bool {
        self.flags & CLOCK_FINAL != 0
    }
}
