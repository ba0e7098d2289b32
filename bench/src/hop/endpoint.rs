//! One side of a measured link: what the ping-pong and streaming loops need from a
//! transport, and which payload flows in which direction.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Result;
use aviary_bench::payload::Payload;
use aviary_bench::Transport;
use aviary_interfaces::topics::RunName;

/// A reply or message later than this is a lost message (the benchmark fails).
pub const TIMEOUT: Duration = Duration::from_secs(5);

/// What a link measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// The peer echoes every message with one of the same size (latency).
    PingPong,
    /// The driver streams messages with a bounded window; the peer acknowledges them
    /// with a small cumulative ack, a `Clock` carrying the last id (throughput).
    Stream,
}

/// Which end of the link this process is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The measuring process (the `bus-hop` command).
    Driver,
    /// The re-executed peer process (`__hop-peer`).
    Peer,
}

/// A link: transport, payload, mode, this process's side, and its namespace.
#[derive(Debug, Clone)]
pub struct Spec {
    pub transport: Transport,
    pub payload: Payload,
    pub mode: Mode,
    pub side: Side,
    /// The run namespace (iceoryx2 prefix and root path) of this link.
    pub run: RunName,
    /// Unix socket path (socket transport).
    pub socket: PathBuf,
}

impl Spec {
    /// Payload of the return direction: the echo, or the ack.
    pub fn back(&self) -> Payload {
        match self.mode {
            Mode::PingPong => self.payload,
            Mode::Stream => Payload::Clock,
        }
    }

    /// Payload this side sends.
    pub fn tx(&self) -> Payload {
        match self.side {
            Side::Driver => self.payload,
            Side::Peer => self.back(),
        }
    }

    /// Payload this side receives.
    pub fn rx(&self) -> Payload {
        match self.side {
            Side::Driver => self.back(),
            Side::Peer => self.payload,
        }
    }
}

/// One side's ports on a link.
pub trait Endpoint {
    /// Sends message `id`: the whole payload is written (into shared memory, or
    /// serialized and written to the socket) and the receiver is woken.
    fn send(&mut self, id: u64) -> Result<()>;

    /// Blocks until at least one message is pending (an error after [`TIMEOUT`]),
    /// receives every pending one, checks it (header and a few points) and calls
    /// `on(id)` for each. Returns how many arrived; 0 after a wake-up whose messages
    /// an earlier call already took.
    fn receive(&mut self, on: &mut dyn FnMut(u64) -> Result<()>) -> Result<usize>;
}
