//! Swarm-level slice topics (`swarm/…`): one sample per frame carries every agent's
//! element as a slice `[E]` under a [`SwarmHeader`] user header. A topic may have
//! several publishers (one per consensus process), each publishing the contiguous
//! part `[first, first + count)` of the agents it hosts; a reader joins the parts of
//! a frame by `first` until they cover `[0, total)`. The recorder writes the joined
//! slice as one message, so a recording is the same for any grouping.
//!
//! Element types put their 8-byte fields first (and their `u32` fields last): the
//! CDR form of a slice is the header, a `u32` count, the padding to the element's
//! alignment and then the raw elements, byte for byte.

use super::Header;
use crate::zero_copy::*;

crate::message! {
    /// User header of a swarm slice: the frame, and which agents the part carries.
    /// `header.vehicle` is `RUN_LEVEL`.
    #[type_name = "aviary::SwarmHeader"]
    pub struct SwarmHeader {
        [""] pub header: Header,
        /// Vehicle index of the first element of this part.
        [""] pub first: u32,
        /// Elements in this part (the slice length).
        [""] pub count: u32,
        /// Agents of the run (the joined slice's length).
        [""] pub total: u32,
        [""] pub pad: u32,
    }
}
crate::impl_stamped!(SwarmHeader);

impl SwarmHeader {
    /// The header of the part `[first, first + count)` of `total` agents.
    pub fn part(header: Header, first: u32, count: u32, total: u32) -> Self {
        Self {
            header,
            first,
            count,
            total,
            pad: 0,
        }
    }

    /// The part covers every agent (a joined slice, or a single publisher's).
    pub fn is_whole(&self) -> bool {
        self.first == 0 && self.count == self.total
    }
}
