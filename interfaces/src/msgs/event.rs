//! Discrete events: mode switches, goal reached, collisions, faults.

use super::Header;
use crate::zero_copy::*;

/// Kinds of [`Event`].
pub mod event_kind {
    /// Planner mode switch; `code` = new mode, `value` = old mode.
    pub const MODE_SWITCH: u32 = 1;
    /// Vehicle reached its goal; `value` = sim time [s].
    pub const GOAL_REACHED: u32 = 2;
    /// Vehicle touches an obstacle (start of contact); `value` = clearance [m].
    pub const COLLISION: u32 = 3;
    /// A fault: a late or dead process, a rejected message; `source` names the culprit.
    pub const FAULT: u32 = 4;
    /// Informational.
    pub const INFO: u32 = 5;
    /// A vehicle left (`code` 1) or re-entered (`code` 0) a geofence; `value` =
    /// distance outside the fence [m] (0 on re-entry).
    pub const GEOFENCE: u32 = 6;
}

/// Capacity of [`Event::source`].
pub const EVENT_SOURCE_LEN: usize = 32;
/// Capacity of [`Event::text`].
pub const EVENT_TEXT_LEN: usize = 160;

crate::message! {
    /// A discrete event. Publishers: sim, planning, supervisor tools.
    /// Consumers: supervisor, recorder.
    #[type_name = "aviary::Event"]
    pub struct Event {
        [""] pub header: Header,
        /// `event_kind::*`.
        [""] pub kind: u32,
        /// Kind-specific code.
        [""] pub code: u32,
        /// Kind-specific value.
        [""] pub value: f64,
        /// Process or role that the event is about (UTF-8, NUL padded).
        [""] pub source: [u8; 32],
        /// Human-readable description (UTF-8, NUL padded).
        [""] pub text: [u8; 160],
    }
}
crate::impl_stamped!(Event);

impl Event {
    /// A new event; `source` and `text` are truncated at a char boundary to fit.
    pub fn new(header: Header, kind: u32, code: u32, value: f64, source: &str, text: &str) -> Self {
        let mut e = Event {
            header,
            kind,
            code,
            value,
            source: [0; EVENT_SOURCE_LEN],
            text: [0; EVENT_TEXT_LEN],
        };
        copy_str(&mut e.source, source);
        copy_str(&mut e.text, text);
        e
    }

    /// `source` as text.
    pub fn source_str(&self) -> String {
        read_str(&self.source)
    }

    /// `text` as text.
    pub fn text_str(&self) -> String {
        read_str(&self.text)
    }
}

fn copy_str(dst: &mut [u8], s: &str) {
    let mut end = s.len().min(dst.len());
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    dst[..end].copy_from_slice(&s.as_bytes()[..end]);
}

fn read_str(src: &[u8]) -> String {
    let end = src.iter().position(|b| *b == 0).unwrap_or(src.len());
    String::from_utf8_lossy(&src[..end]).into_owned()
}
