//! The measuring loops (driver side) and their counterparts (peer side), written once
//! over [`Endpoint`] so every transport runs exactly the same protocol.

use std::time::{Duration, Instant};

use anyhow::{bail, Result};

use super::endpoint::Endpoint;

/// Ping-pong of messages `first..first + count`: send one, block until its echo is
/// back. Returns each round trip / 2 [ns] (the one-way hop latency).
pub fn ping_pong(ep: &mut dyn Endpoint, first: u64, count: usize) -> Result<Vec<u64>> {
    let mut one_way = Vec::with_capacity(count);
    for id in first..first + count as u64 {
        let t0 = Instant::now();
        ep.send(id)?;
        let mut back = false;
        while !back {
            ep.receive(&mut |got| {
                if got != id || back {
                    bail!("sent {id}, got back {got}: lost, reordered or duplicated");
                }
                back = true;
                Ok(())
            })?;
        }
        one_way.push((t0.elapsed().as_nanos() / 2) as u64);
    }
    Ok(one_way)
}

/// The peer of [`ping_pong`]: echoes messages `0..count` in order, each with a message
/// of the same payload and id.
pub fn echo(ep: &mut dyn Endpoint, count: usize) -> Result<()> {
    let mut next = 0u64;
    let mut pending = Vec::with_capacity(4);
    while next < count as u64 {
        ep.receive(&mut |id| {
            if id != next + pending.len() as u64 {
                bail!(
                    "expected {}, got {id}: lost or reordered",
                    next + pending.len() as u64
                );
            }
            pending.push(id);
            Ok(())
        })?;
        for id in pending.drain(..) {
            ep.send(id)?;
            next += 1;
        }
    }
    Ok(())
}

/// Streams messages `first..first + count` with at most `window` unacknowledged, and
/// returns the time from the first send to the last acknowledgement.
pub fn stream(ep: &mut dyn Endpoint, first: u64, count: usize, window: usize) -> Result<Duration> {
    let end = first + count as u64;
    let mut next = first;
    let mut acked = first;
    let t0 = Instant::now();
    while acked < end {
        while next < end && next - acked < window as u64 {
            ep.send(next)?;
            next += 1;
        }
        ep.receive(&mut |ack| {
            if ack < acked || ack >= next {
                bail!("ack {ack} outside the window {acked}..{next}");
            }
            acked = ack + 1;
            Ok(())
        })?;
    }
    Ok(t0.elapsed())
}

/// The peer of [`stream`]: receives messages `0..count` in order and acknowledges
/// the last of every batch it drained (cumulative ack).
pub fn sink(ep: &mut dyn Endpoint, count: usize) -> Result<()> {
    let mut next = 0u64;
    while next < count as u64 {
        let before = next;
        ep.receive(&mut |id| {
            if id != next {
                bail!("expected {next}, got {id}: lost or reordered");
            }
            next += 1;
            Ok(())
        })?;
        if next > before {
            ep.send(next - 1)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::collections::VecDeque;

    use super::*;

    /// An in-process loopback: what is sent comes back (ping-pong) or is acknowledged.
    struct Loopback {
        queue: VecDeque<u64>,
        drop_id: Option<u64>,
    }

    impl Endpoint for Loopback {
        fn send(&mut self, id: u64) -> Result<()> {
            if Some(id) != self.drop_id {
                self.queue.push_back(id);
            }
            Ok(())
        }
        fn receive(&mut self, on: &mut dyn FnMut(u64) -> Result<()>) -> Result<usize> {
            let n = self.queue.len();
            if n == 0 {
                bail!("lost");
            }
            for id in self.queue.drain(..) {
                on(id)?;
            }
            Ok(n)
        }
    }

    #[test]
    fn loops_over_a_loopback() {
        let mut ep = Loopback {
            queue: VecDeque::new(),
            drop_id: None,
        };
        assert_eq!(ping_pong(&mut ep, 0, 5).expect("ping-pong").len(), 5);
        stream(&mut ep, 5, 20, 4).expect("stream");
    }

    #[test]
    fn a_lost_message_fails() {
        let mut ep = Loopback {
            queue: VecDeque::new(),
            drop_id: Some(3),
        };
        assert!(ping_pong(&mut ep, 0, 5).is_err());
        let mut ep = Loopback {
            queue: VecDeque::from([0, 2]),
            drop_id: None,
        };
        assert!(echo(&mut ep, 3).is_err());
    }
}
