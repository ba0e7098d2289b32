//! The header every message starts with.

use crate::zero_copy::*;

/// `vehicle` value of run-level messages (clock, run events, recorder acks).
pub const RUN_LEVEL: u32 = u32::MAX;

/// Coordinate frame of a message's geometric fields.
pub mod frame_id {
    /// World frame, ENU, z up.
    pub const WORLD: u32 = 0;
    /// Vehicle body frame (x forward, y left, z up).
    pub const BODY: u32 = 1;
    /// Sensor frame (x forward along the optical axis, y left, z up).
    pub const SENSOR: u32 = 2;
}

crate::message! {
    /// Common header: sim time, lockstep frame, per-publisher sequence number, vehicle
    /// and coordinate frame. Written by every publisher; `seq` is filled by the bus.
    #[type_name = "aviary::Header"]
    pub struct Header {
        /// Simulated time of the data.
        ["ns"] pub stamp_ns: u64,
        /// Lockstep frame index the data belongs to.
        [""] pub frame: u64,
        /// Per-topic, per-publisher sequence number, 0, 1, 2, … (gaps = lost messages).
        [""] pub seq: u64,
        /// Vehicle index, or `RUN_LEVEL` (u32::MAX) for run-level messages.
        [""] pub vehicle: u32,
        /// Coordinate frame of geometric fields (`frame_id::WORLD`, `BODY`, `SENSOR`).
        [""] pub frame_id: u32,
    }
}

impl Header {
    /// A header for `vehicle` at lockstep `frame` with sim time `stamp_ns`.
    pub fn new(vehicle: u32, frame: u64, stamp_ns: u64, frame_id: u32) -> Self {
        Self {
            stamp_ns,
            frame,
            seq: 0,
            vehicle,
            frame_id,
        }
    }
}

/// Messages that start with a [`Header`].
pub trait Stamped {
    fn header(&self) -> &Header;
    fn header_mut(&mut self) -> &mut Header;
}

/// Implements [`Stamped`] for messages whose first field is `header: Header`.
#[macro_export]
macro_rules! impl_stamped {
    ($($t:ty),* $(,)?) => {$(
        impl $crate::msgs::Stamped for $t {
            fn header(&self) -> &$crate::msgs::Header { &self.header }
            fn header_mut(&mut self) -> &mut $crate::msgs::Header { &mut self.header }
        }
    )*};
}
