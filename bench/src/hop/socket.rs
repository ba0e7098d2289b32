//! The serialized baseline: the same structs (serde mirrors) encoded with postcard into
//! length-prefixed frames over a Unix domain stream socket, blocking reads with a
//! timeout. Each message is serialized whole on send and deserialized whole (into a
//! fresh `Vec` of points) on receive, as a serializing middleware does.

use std::io::{BufReader, ErrorKind};
use std::os::unix::net::{UnixListener, UnixStream};

use anyhow::{Context, Result};
use aviary_bench::frame::{self, FrameError};
use aviary_bench::mirror::{ClockMsg, CloudMsg, PointMsg};
use aviary_bench::payload::{self, Payload};
use aviary_interfaces::msgs::{Clock, CloudHeader};

use super::endpoint::{Endpoint, Side, Spec, TIMEOUT};

enum Tx {
    Clock,
    /// The producer's cloud; each send stamps its header and probe points and
    /// serializes all of it.
    Cloud(CloudMsg),
}

struct SocketEndpoint {
    reader: BufReader<UnixStream>,
    writer: UnixStream,
    wbuf: Vec<u8>,
    rbuf: Vec<u8>,
    tx: Tx,
    rx: Payload,
}

fn read_error(e: FrameError) -> anyhow::Error {
    match e {
        FrameError::Io(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
            anyhow::anyhow!("no message within {TIMEOUT:?} (lost)")
        }
        FrameError::Io(e) if e.kind() == ErrorKind::UnexpectedEof => {
            anyhow::anyhow!("the other side closed the socket")
        }
        e => e.into(),
    }
}

impl Endpoint for SocketEndpoint {
    fn send(&mut self, id: u64) -> Result<()> {
        match &mut self.tx {
            Tx::Clock => {
                let msg = ClockMsg::from(&payload::clock(id));
                frame::write(&mut self.writer, &msg, &mut self.wbuf)?;
            }
            Tx::Cloud(msg) => {
                let n = msg.points.len();
                msg.header = (&payload::cloud_header(id, n)).into();
                if n > 0 {
                    for i in payload::probe_indices(n) {
                        msg.points[i] = PointMsg::from(payload::point(i, id));
                    }
                }
                frame::write(&mut self.writer, msg, &mut self.wbuf)?;
            }
        }
        Ok(())
    }

    fn receive(&mut self, on: &mut dyn FnMut(u64) -> Result<()>) -> Result<usize> {
        let id = match self.rx {
            Payload::Clock => {
                let m: ClockMsg =
                    frame::read(&mut self.reader, &mut self.rbuf).map_err(read_error)?;
                payload::check_clock(&Clock::from(&m))?
            }
            Payload::Cloud { points } => {
                let m: CloudMsg =
                    frame::read(&mut self.reader, &mut self.rbuf).map_err(read_error)?;
                let header = CloudHeader::from(&m.header);
                payload::check_cloud(&header, m.points.len(), points, |i| {
                    let p = &m.points[i];
                    [p.x, p.y, p.z]
                })?
            }
        };
        on(id)?;
        Ok(1)
    }
}

/// Runs `f` with this side's socket endpoint: the driver listens (before `ready`
/// starts the peer) and accepts, the peer connects and then calls `ready`.
pub fn with_endpoint(
    spec: &Spec,
    ready: &mut dyn FnMut() -> Result<()>,
    f: &mut dyn FnMut(&mut dyn Endpoint) -> Result<()>,
) -> Result<()> {
    let stream = match spec.side {
        Side::Driver => {
            let listener = UnixListener::bind(&spec.socket)
                .with_context(|| format!("bind {}", spec.socket.display()))?;
            // The peer announces readiness after it connected: accept cannot block.
            ready()?;
            let (stream, _) = listener.accept().context("accept")?;
            stream
        }
        Side::Peer => {
            let stream = UnixStream::connect(&spec.socket)
                .with_context(|| format!("connect {}", spec.socket.display()))?;
            ready()?;
            stream
        }
    };
    stream.set_read_timeout(Some(TIMEOUT))?;
    stream.set_write_timeout(Some(TIMEOUT))?;
    let writer = stream.try_clone()?;
    let tx = match spec.tx() {
        Payload::Clock => Tx::Clock,
        Payload::Cloud { points } => Tx::Cloud(CloudMsg {
            header: (&payload::cloud_header(0, points)).into(),
            points: (0..points).map(|i| payload::point(i, 0).into()).collect(),
        }),
    };
    let mut ep = SocketEndpoint {
        reader: BufReader::with_capacity(64 << 10, stream),
        writer,
        wbuf: Vec::new(),
        rbuf: Vec::new(),
        tx,
        rx: spec.rx(),
    };
    f(&mut ep)
}
