//! Bare iceoryx2, the physical floor: the same payload types over raw pub-sub plus an
//! event service (notifier/listener), loaning samples and writing them in place,
//! blocking in `Listener::timed_wait`. Its own iceoryx2 config (prefix and root path
//! of the link's namespace), minimal QoS.

use std::time::Instant;

use anyhow::{bail, Result};
use aviary_bench::payload::{self, Payload};
use aviary_interfaces::msgs::{Clock, CloudHeader, Point};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use super::endpoint::{Endpoint, Side, Spec, TIMEOUT};
use crate::iox::{event, io, node, service_name, Svc};

/// Subscriber buffer (as Aviary's cloud topics: holds the streaming window).
const BUFFER: usize = 8;

enum Tx {
    Clock(Publisher<Svc, Clock, ()>),
    Cloud(Publisher<Svc, [Point], CloudHeader>, usize),
}

enum Rx {
    Clock(Subscriber<Svc, Clock, ()>),
    Cloud(Subscriber<Svc, [Point], CloudHeader>, usize),
}

fn open_tx(node: &Node<Svc>, name: &str, payload: Payload) -> Result<Tx> {
    let b = node.service_builder(&service_name(name)?);
    Ok(match payload {
        Payload::Clock => {
            let svc = io(
                "open service",
                b.publish_subscribe::<Clock>()
                    .max_publishers(1)
                    .max_subscribers(1)
                    .subscriber_max_buffer_size(BUFFER)
                    .history_size(0)
                    .enable_safe_overflow(true)
                    .open_or_create(),
            )?;
            Tx::Clock(io("create publisher", svc.publisher_builder().create())?)
        }
        Payload::Cloud { points } => {
            let svc = io(
                "open service",
                b.publish_subscribe::<[Point]>()
                    .user_header::<CloudHeader>()
                    .max_publishers(1)
                    .max_subscribers(1)
                    .subscriber_max_buffer_size(BUFFER)
                    .history_size(0)
                    .enable_safe_overflow(true)
                    .open_or_create(),
            )?;
            let p = svc
                .publisher_builder()
                .initial_max_slice_len(points)
                .create();
            Tx::Cloud(io("create publisher", p)?, points)
        }
    })
}

fn open_rx(node: &Node<Svc>, name: &str, payload: Payload) -> Result<Rx> {
    let b = node.service_builder(&service_name(name)?);
    Ok(match payload {
        Payload::Clock => {
            let svc = io(
                "open service",
                b.publish_subscribe::<Clock>()
                    .max_publishers(1)
                    .max_subscribers(1)
                    .subscriber_max_buffer_size(BUFFER)
                    .history_size(0)
                    .enable_safe_overflow(true)
                    .open_or_create(),
            )?;
            Rx::Clock(io("create subscriber", svc.subscriber_builder().create())?)
        }
        Payload::Cloud { points } => {
            let svc = io(
                "open service",
                b.publish_subscribe::<[Point]>()
                    .user_header::<CloudHeader>()
                    .max_publishers(1)
                    .max_subscribers(1)
                    .subscriber_max_buffer_size(BUFFER)
                    .history_size(0)
                    .enable_safe_overflow(true)
                    .open_or_create(),
            )?;
            Rx::Cloud(
                io("create subscriber", svc.subscriber_builder().create())?,
                points,
            )
        }
    })
}

struct BareEndpoint {
    tx: Tx,
    notifier: Notifier<Svc>,
    rx: Rx,
    listener: Listener<Svc>,
}

impl BareEndpoint {
    fn drain(&self, on: &mut dyn FnMut(u64) -> Result<()>) -> Result<usize> {
        let mut n = 0;
        match &self.rx {
            Rx::Clock(s) => {
                while let Some(sample) = io("receive", s.receive())? {
                    on(payload::check_clock(sample.payload())?)?;
                    n += 1;
                }
            }
            Rx::Cloud(s, points) => {
                while let Some(sample) = io("receive", s.receive())? {
                    let id = payload::check_cloud_points(
                        sample.user_header(),
                        sample.payload(),
                        *points,
                    )?;
                    drop(sample);
                    on(id)?;
                    n += 1;
                }
            }
        }
        Ok(n)
    }
}

impl Endpoint for BareEndpoint {
    fn send(&mut self, id: u64) -> Result<()> {
        match &self.tx {
            Tx::Clock(p) => {
                let sample = io("loan", p.loan_uninit())?;
                io("send", sample.write_payload(payload::clock(id)).send())?;
            }
            Tx::Cloud(p, points) => {
                let mut sample = io("loan", p.loan_slice_uninit(*points))?;
                *sample.user_header_mut() = payload::cloud_header(id, *points);
                let sample = sample.write_from_fn(|i| {
                    let [x, y, z] = payload::point(i, id);
                    Point { x, y, z }
                });
                io("send", sample.send())?;
            }
        }
        io("notify", self.notifier.notify())?;
        Ok(())
    }

    fn receive(&mut self, on: &mut dyn FnMut(u64) -> Result<()>) -> Result<usize> {
        let start = Instant::now();
        loop {
            let woken = io("wait", self.listener.timed_wait(|_| {}, TIMEOUT))?;
            if woken > 0 {
                return self.drain(on);
            }
            if start.elapsed() >= TIMEOUT {
                bail!("no message within {TIMEOUT:?} (lost)");
            }
        }
    }
}

/// Runs `f` with this side's bare iceoryx2 endpoint; `ready` is called once its
/// ports exist.
pub fn with_endpoint(
    spec: &Spec,
    ready: &mut dyn FnMut() -> Result<()>,
    f: &mut dyn FnMut(&mut dyn Endpoint) -> Result<()>,
) -> Result<()> {
    let (name, tx_name, rx_name) = match spec.side {
        Side::Driver => ("hop-driver", "bench/forward", "bench/back"),
        Side::Peer => ("hop-peer", "bench/back", "bench/forward"),
    };
    let node = node(&spec.run, name)?;
    let listener = io(
        "create listener",
        event(&node, rx_name)?.listener_builder().create(),
    )?;
    let rx = open_rx(&node, rx_name, spec.rx())?;
    let tx = open_tx(&node, tx_name, spec.tx())?;
    let notifier = io(
        "create notifier",
        event(&node, tx_name)?.notifier_builder().create(),
    )?;
    ready()?;
    let mut ep = BareEndpoint {
        tx,
        notifier,
        rx,
        listener,
    };
    f(&mut ep)
}
