//! What the benchmarks send: the real `Clock` message and `[Point]` clouds with a
//! `CloudHeader`, filled from a message id (carried in `header.frame`) so the receiver
//! can check that it got the message it expected, intact, by reading the header and a
//! few points ("touching" the data, so nothing is optimised away).

use aviary_interfaces::msgs::{Clock, CloudHeader, Header, Point, RUN_LEVEL};

/// The payload of one benchmark case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Payload {
    /// One `aviary::Clock` (the small-message case).
    Clock,
    /// A point cloud of `points` 12-byte points under a `CloudHeader`.
    Cloud { points: usize },
}

/// A received message is not what was sent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CorruptError {
    #[error("cloud {id}: {got} points, expected {expected}")]
    Length {
        id: u64,
        expected: usize,
        got: usize,
    },
    #[error("clock {id}: fields do not match its id")]
    Clock { id: u64 },
    #[error("cloud {id}: header does not match its id")]
    CloudHeader { id: u64 },
    #[error("cloud {id}: point {index} is {got:?}, expected {expected:?}")]
    Point {
        id: u64,
        index: usize,
        got: [f32; 3],
        expected: [f32; 3],
    },
}

/// A payload spec that does not parse (`clock` or `cloud:<points>`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("bad payload `{0}`: use `clock` or `cloud:<points>` with 1 or more points")]
pub struct PayloadParseError(pub String);

/// Marker mixed into `Clock::final_frame` so a clock's fields depend on its id.
const CLOCK_MAGIC: u64 = 0x5eed_c10c_0000_0001;
/// `Clock::dt_ns` of every benchmark clock.
const CLOCK_DT_NS: u64 = 1_000_000;

impl Payload {
    /// The largest cloud of 12-byte points whose point data fits in `bytes`.
    pub fn cloud_of_bytes(bytes: usize) -> Payload {
        Payload::Cloud {
            points: (bytes / size_of::<Point>()).max(1),
        }
    }

    /// Bytes of one message as the bus carries it (payload + user header).
    pub fn bytes(self) -> usize {
        match self {
            Payload::Clock => size_of::<Clock>(),
            Payload::Cloud { points } => size_of::<CloudHeader>() + points * size_of::<Point>(),
        }
    }

    /// Points of a cloud, 0 for the clock.
    pub fn points(self) -> usize {
        match self {
            Payload::Clock => 0,
            Payload::Cloud { points } => points,
        }
    }

    /// Table label, e.g. `Clock (56 B)`, `cloud 64 KiB (5461 pts)`.
    pub fn label(self) -> String {
        match self {
            Payload::Clock => format!("Clock ({} B)", size_of::<Clock>()),
            Payload::Cloud { points } => {
                // 12-byte points cannot fill 2^n bytes exactly: round to whole KiB.
                let kib = (points * size_of::<Point>()) as f64 / 1024.0;
                let size = if kib.round() >= 1024.0 {
                    format!("{:.0} MiB", kib / 1024.0)
                } else {
                    format!("{kib:.0} KiB")
                };
                format!("cloud {size} ({points} pts)")
            }
        }
    }
}

impl std::str::FromStr for Payload {
    type Err = PayloadParseError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || PayloadParseError(s.to_string());
        if s == "clock" {
            return Ok(Payload::Clock);
        }
        let n: usize = s
            .strip_prefix("cloud:")
            .ok_or_else(bad)?
            .parse()
            .map_err(|_| bad())?;
        if n == 0 {
            return Err(bad());
        }
        Ok(Payload::Cloud { points: n })
    }
}

impl std::fmt::Display for Payload {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Payload::Clock => f.write_str("clock"),
            Payload::Cloud { points } => write!(f, "cloud:{points}"),
        }
    }
}

/// The clock message with id `id`.
pub fn clock(id: u64) -> Clock {
    Clock {
        header: Header::new(RUN_LEVEL, id, id.wrapping_mul(CLOCK_DT_NS), 0),
        dt_ns: CLOCK_DT_NS,
        final_frame: id ^ CLOCK_MAGIC,
        flags: 0,
        pad: 0,
    }
}

/// Checks a received clock; returns its id.
pub fn check_clock(c: &Clock) -> Result<u64, CorruptError> {
    let id = c.header.frame;
    let ok = c.dt_ns == CLOCK_DT_NS
        && c.final_frame == id ^ CLOCK_MAGIC
        && c.header.stamp_ns == id.wrapping_mul(CLOCK_DT_NS)
        && c.flags == 0;
    if ok {
        Ok(id)
    } else {
        Err(CorruptError::Clock { id })
    }
}

/// Point `i` of cloud `id` (exact in f32 for i, id < 2^24).
pub fn point(i: usize, id: u64) -> [f32; 3] {
    [(i & 0xff_ffff) as f32, (id & 0xff_ffff) as f32, -1.0]
}

/// The points a receiver checks: first, two inner ones, last.
pub fn probe_indices(n: usize) -> [usize; 4] {
    let last = n.saturating_sub(1);
    [0, n / 3, 2 * n / 3, last]
}

/// Writes the probe points of cloud `id` into `points` (a sender's reusable buffer).
pub fn stamp_probes(points: &mut [[f32; 3]], id: u64) {
    if points.is_empty() {
        return;
    }
    for i in probe_indices(points.len()) {
        points[i] = point(i, id);
    }
}

/// The header of cloud `id` with `points` points (a `points` × 1 image).
pub fn cloud_header(id: u64, points: usize) -> CloudHeader {
    CloudHeader {
        header: Header::new(0, id, id.wrapping_mul(CLOCK_DT_NS), 2),
        sensor_position: [0.0, 0.0, 2.0],
        sensor_attitude: [1.0, 0.0, 0.0, 0.0],
        width: points as u32,
        height: 1,
        range_max: 10.0,
    }
}

/// Checks a received cloud (`n` points, read through `at`) against what cloud
/// `header.header.frame` should be; returns its id.
pub fn check_cloud(
    header: &CloudHeader,
    n: usize,
    expected_points: usize,
    at: impl Fn(usize) -> [f32; 3],
) -> Result<u64, CorruptError> {
    let id = header.header.frame;
    if n != expected_points {
        return Err(CorruptError::Length {
            id,
            expected: expected_points,
            got: n,
        });
    }
    if header.width as usize != n
        || header.height != 1
        || header.header.stamp_ns != id.wrapping_mul(CLOCK_DT_NS)
    {
        return Err(CorruptError::CloudHeader { id });
    }
    if n == 0 {
        return Ok(id);
    }
    for index in probe_indices(n) {
        let got = at(index);
        let expected = point(index, id);
        if got != expected {
            return Err(CorruptError::Point {
                id,
                index,
                got,
                expected,
            });
        }
    }
    Ok(id)
}

/// `check_cloud` for a `[Point]` slice (the bus's sample).
pub fn check_cloud_points(
    header: &CloudHeader,
    points: &[Point],
    expected_points: usize,
) -> Result<u64, CorruptError> {
    check_cloud(header, points.len(), expected_points, |i| {
        let p = &points[i];
        [p.x, p.y, p.z]
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_size_is_56_bytes() {
        // The issue calls it the "64 B" case; the real Clock is 56 B (32 B header +
        // dt_ns + final_frame + flags + pad). The table prints the real size.
        assert_eq!(size_of::<Clock>(), 56);
        assert_eq!(Payload::Clock.bytes(), 56);
        assert_eq!(Payload::Clock.label(), "Clock (56 B)");
    }

    #[test]
    fn cloud_sizes() {
        let small = Payload::cloud_of_bytes(64 << 10);
        let big = Payload::cloud_of_bytes(1 << 20);
        assert_eq!(small, Payload::Cloud { points: 5461 });
        assert_eq!(big, Payload::Cloud { points: 87381 });
        assert_eq!(size_of::<CloudHeader>(), 104);
        assert_eq!(big.bytes(), 104 + 87381 * 12);
        assert_eq!(small.label(), "cloud 64 KiB (5461 pts)");
        assert_eq!(big.label(), "cloud 1 MiB (87381 pts)");
    }

    #[test]
    fn payload_spec_round_trips() {
        for p in [Payload::Clock, Payload::Cloud { points: 5461 }] {
            assert_eq!(p.to_string().parse::<Payload>(), Ok(p));
        }
        for bad in ["", "cloud", "cloud:", "cloud:0", "cloud:x", "Clock"] {
            assert!(bad.parse::<Payload>().is_err(), "{bad}");
        }
    }

    #[test]
    fn clock_checks() {
        let c = clock(41);
        assert_eq!(check_clock(&c), Ok(41));
        let mut bad = c;
        bad.final_frame ^= 1;
        assert_eq!(check_clock(&bad), Err(CorruptError::Clock { id: 41 }));
        let mut other = clock(42);
        other.header.frame = 41;
        assert!(check_clock(&other).is_err());
    }

    #[test]
    fn cloud_checks_probes_and_length() {
        let n = 100;
        let mut pts: Vec<[f32; 3]> = (0..n).map(|i| point(i, 0)).collect();
        stamp_probes(&mut pts, 7);
        let h = cloud_header(7, n);
        assert_eq!(check_cloud(&h, n, n, |i| pts[i]), Ok(7));
        // A stale message (probes of another id) is caught.
        let h8 = cloud_header(8, n);
        assert!(matches!(
            check_cloud(&h8, n, n, |i| pts[i]),
            Err(CorruptError::Point { id: 8, .. })
        ));
        // Wrong length.
        assert!(matches!(
            check_cloud(&h, n, n + 1, |i| pts[i]),
            Err(CorruptError::Length { .. })
        ));
        // A flipped probe point.
        pts[n / 3][2] = 0.0;
        assert!(check_cloud(&h, n, n, |i| pts[i]).is_err());
    }

    #[test]
    fn one_point_cloud() {
        let mut pts = vec![[0.0; 3]];
        stamp_probes(&mut pts, 3);
        assert_eq!(check_cloud(&cloud_header(3, 1), 1, 1, |i| pts[i]), Ok(3));
        stamp_probes(&mut [], 3);
    }
}
