//! Serde mirrors of the Aviary messages the socket baseline sends. The interfaces'
//! messages are `#[repr(C)]` plain old data without serde derives (on purpose: the
//! bus never serializes), so the baseline carries field-for-field copies, as a user of
//! a serializing middleware would define them.

use aviary_interfaces::msgs::{Clock, CloudHeader, Header, Point};
use serde::{Deserialize, Serialize};

/// Mirror of [`Header`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HeaderMsg {
    pub stamp_ns: u64,
    pub frame: u64,
    pub seq: u64,
    pub vehicle: u32,
    pub frame_id: u32,
}

/// Mirror of [`Clock`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClockMsg {
    pub header: HeaderMsg,
    pub dt_ns: u64,
    pub final_frame: u64,
    pub flags: u32,
    pub pad: u32,
}

/// Mirror of [`Point`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointMsg {
    pub x: f32,
    pub y: f32,
    pub z: f32,
}

/// Mirror of [`CloudHeader`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CloudHeaderMsg {
    pub header: HeaderMsg,
    pub sensor_position: [f64; 3],
    pub sensor_attitude: [f64; 4],
    pub width: u32,
    pub height: u32,
    pub range_max: f64,
}

/// A whole cloud message: header and points (what the bus carries as user header +
/// `[Point]` slice).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CloudMsg {
    pub header: CloudHeaderMsg,
    pub points: Vec<PointMsg>,
}

impl From<&Header> for HeaderMsg {
    fn from(h: &Header) -> Self {
        HeaderMsg {
            stamp_ns: h.stamp_ns,
            frame: h.frame,
            seq: h.seq,
            vehicle: h.vehicle,
            frame_id: h.frame_id,
        }
    }
}

impl From<&HeaderMsg> for Header {
    fn from(h: &HeaderMsg) -> Self {
        Header {
            stamp_ns: h.stamp_ns,
            frame: h.frame,
            seq: h.seq,
            vehicle: h.vehicle,
            frame_id: h.frame_id,
        }
    }
}

impl From<&Clock> for ClockMsg {
    fn from(c: &Clock) -> Self {
        ClockMsg {
            header: (&c.header).into(),
            dt_ns: c.dt_ns,
            final_frame: c.final_frame,
            flags: c.flags,
            pad: c.pad,
        }
    }
}

impl From<&ClockMsg> for Clock {
    fn from(c: &ClockMsg) -> Self {
        Clock {
            header: (&c.header).into(),
            dt_ns: c.dt_ns,
            final_frame: c.final_frame,
            flags: c.flags,
            pad: c.pad,
        }
    }
}

impl From<&Point> for PointMsg {
    fn from(p: &Point) -> Self {
        PointMsg {
            x: p.x,
            y: p.y,
            z: p.z,
        }
    }
}

impl From<[f32; 3]> for PointMsg {
    fn from([x, y, z]: [f32; 3]) -> Self {
        PointMsg { x, y, z }
    }
}

impl From<&CloudHeader> for CloudHeaderMsg {
    fn from(h: &CloudHeader) -> Self {
        CloudHeaderMsg {
            header: (&h.header).into(),
            sensor_position: h.sensor_position,
            sensor_attitude: h.sensor_attitude,
            width: h.width,
            height: h.height,
            range_max: h.range_max,
        }
    }
}

impl From<&CloudHeaderMsg> for CloudHeader {
    fn from(h: &CloudHeaderMsg) -> Self {
        CloudHeader {
            header: (&h.header).into(),
            sensor_position: h.sensor_position,
            sensor_attitude: h.sensor_attitude,
            width: h.width,
            height: h.height,
            range_max: h.range_max,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::payload;

    #[test]
    fn clock_mirror_round_trips() {
        let c = payload::clock(9);
        let m = ClockMsg::from(&c);
        assert_eq!(Clock::from(&m), c);
        let bytes = postcard::to_allocvec(&m).expect("serialize");
        let back: ClockMsg = postcard::from_bytes(&bytes).expect("deserialize");
        assert_eq!(back, m);
    }

    #[test]
    fn cloud_mirror_round_trips() {
        let h = payload::cloud_header(3, 2);
        let m = CloudMsg {
            header: (&h).into(),
            points: vec![payload::point(0, 3).into(), payload::point(1, 3).into()],
        };
        assert_eq!(CloudHeader::from(&m.header), h);
        let bytes = postcard::to_allocvec(&m).expect("serialize");
        let back: CloudMsg = postcard::from_bytes(&bytes).expect("deserialize");
        assert_eq!(back, m);
        assert_eq!(
            PointMsg::from(&Point {
                x: 1.0,
                y: 2.0,
                z: 3.0
            })
            .z,
            3.0
        );
    }
}
