//! Length-prefixed frames of the socket baseline: a little-endian `u32` byte count,
//! then the postcard encoding of one message.

use std::io::{Read, Write};

use serde::de::DeserializeOwned;
use serde::Serialize;

/// Largest frame accepted on read [B] (a 1 MiB cloud is ~1 MiB; anything far larger
/// is a corrupt length prefix).
pub const MAX_FRAME_BYTES: usize = 64 << 20;

/// A frame could not be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FrameError {
    #[error("serialize: {0}")]
    Encode(postcard::Error),
    #[error("deserialize: {0}")]
    Decode(postcard::Error),
    #[error("frame of {len} B exceeds the {max} B limit")]
    TooLarge { len: usize, max: usize },
    #[error("frame of {len} B has {trailing} B after its message")]
    Trailing { len: usize, trailing: usize },
    #[error("socket: {0}")]
    Io(#[from] std::io::Error),
}

/// Encodes `msg` as one frame into `buf` (cleared first; its allocation is reused).
pub fn encode<T: Serialize>(msg: &T, buf: &mut Vec<u8>) -> Result<(), FrameError> {
    let mut out = std::mem::take(buf);
    out.clear();
    out.extend_from_slice(&[0; 4]);
    let mut out = postcard::to_extend(msg, out).map_err(FrameError::Encode)?;
    let len = out.len() - 4;
    if len > MAX_FRAME_BYTES {
        return Err(FrameError::TooLarge {
            len,
            max: MAX_FRAME_BYTES,
        });
    }
    out[..4].copy_from_slice(&(len as u32).to_le_bytes());
    *buf = out;
    Ok(())
}

/// Encodes `msg` and writes the frame with one `write_all`.
pub fn write<T: Serialize>(
    w: &mut impl Write,
    msg: &T,
    buf: &mut Vec<u8>,
) -> Result<(), FrameError> {
    encode(msg, buf)?;
    w.write_all(buf)?;
    Ok(())
}

/// Reads one frame (blocking) into `buf` (its allocation is reused) and decodes it.
pub fn read<T: DeserializeOwned>(r: &mut impl Read, buf: &mut Vec<u8>) -> Result<T, FrameError> {
    let mut len = [0u8; 4];
    r.read_exact(&mut len)?;
    let len = u32::from_le_bytes(len) as usize;
    if len > MAX_FRAME_BYTES {
        return Err(FrameError::TooLarge {
            len,
            max: MAX_FRAME_BYTES,
        });
    }
    buf.resize(len, 0);
    r.read_exact(&mut buf[..len])?;
    let (msg, rest) = postcard::take_from_bytes(&buf[..len]).map_err(FrameError::Decode)?;
    if !rest.is_empty() {
        return Err(FrameError::Trailing {
            len,
            trailing: rest.len(),
        });
    }
    Ok(msg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mirror::{ClockMsg, CloudMsg, PointMsg};
    use crate::payload;

    fn cloud(id: u64, n: usize) -> CloudMsg {
        CloudMsg {
            header: (&payload::cloud_header(id, n)).into(),
            points: (0..n).map(|i| payload::point(i, id).into()).collect(),
        }
    }

    #[test]
    fn frames_round_trip_back_to_back() {
        let mut wire = Vec::new();
        let mut buf = Vec::new();
        let c = ClockMsg::from(&payload::clock(5));
        let big = cloud(6, 5461);
        write(&mut wire, &c, &mut buf).expect("write clock");
        write(&mut wire, &big, &mut buf).expect("write cloud");
        write(&mut wire, &c, &mut buf).expect("write clock again");

        let mut r = std::io::Cursor::new(wire);
        let mut rbuf = Vec::new();
        assert_eq!(read::<ClockMsg>(&mut r, &mut rbuf).expect("clock"), c);
        assert_eq!(read::<CloudMsg>(&mut r, &mut rbuf).expect("cloud"), big);
        assert_eq!(read::<ClockMsg>(&mut r, &mut rbuf).expect("clock"), c);
        // End of stream.
        assert!(matches!(
            read::<ClockMsg>(&mut r, &mut rbuf),
            Err(FrameError::Io(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof
        ));
    }

    #[test]
    fn length_prefix_counts_the_message() {
        let mut buf = vec![9; 100];
        let p = PointMsg {
            x: 1.0,
            y: 2.0,
            z: 3.0,
        };
        encode(&p, &mut buf).expect("encode");
        assert_eq!(buf.len(), 4 + 12);
        assert_eq!(&buf[..4], &12u32.to_le_bytes());
    }

    #[test]
    fn rejects_oversized_truncated_and_trailing() {
        let mut rbuf = Vec::new();
        let huge = ((MAX_FRAME_BYTES + 1) as u32).to_le_bytes();
        assert!(matches!(
            read::<ClockMsg>(&mut &huge[..], &mut rbuf),
            Err(FrameError::TooLarge { .. })
        ));

        let mut buf = Vec::new();
        encode(&cloud(1, 10), &mut buf).expect("encode");
        let truncated = &buf[..buf.len() - 1];
        assert!(matches!(
            read::<CloudMsg>(&mut &truncated[..], &mut rbuf),
            Err(FrameError::Io(_))
        ));

        // A one-byte frame read as a clock: too short to decode.
        let mut pbuf = Vec::new();
        encode(&0u8, &mut pbuf).expect("encode");
        assert!(matches!(
            read::<ClockMsg>(&mut &pbuf[..], &mut rbuf),
            Err(FrameError::Decode(_))
        ));

        // A clock frame read as a point: decodes with bytes left over.
        let mut cbuf = Vec::new();
        encode(&ClockMsg::from(&payload::clock(1)), &mut cbuf).expect("encode");
        assert!(matches!(
            read::<PointMsg>(&mut &cbuf[..], &mut rbuf),
            Err(FrameError::Trailing { .. })
        ));
    }
}
