//! The Aviary transport: the typed bus exactly as the services use it —
//! `Bus::publisher`/`subscriber` for the clock, `CloudPublisher`/`CloudSubscriber` for
//! clouds, each publish followed by the companion event notify, and a `Waiter`
//! (WaitSet) to block on. Topics come from `Topics::new` over a scenario whose camera
//! holds the cloud.

use anyhow::{bail, Context, Result};
use aviary_bench::payload::{self, Payload};
use aviary_bench::scenario::scenario_for;
use aviary_interfaces::bus::{
    waitset, Bus, CloudPublisher, CloudSubscriber, Listener, Publisher, Subscriber, WaitOutcome,
    Waiter,
};
use aviary_interfaces::msgs::{Clock, Point};
use aviary_interfaces::topics::{RunName, Topics};

use super::endpoint::{Endpoint, Side, Spec, TIMEOUT};

enum Tx {
    Clock(Publisher<Clock>),
    Cloud {
        publisher: CloudPublisher,
        /// Points per cloud; each send generates them straight into the loaned
        /// sample (`publish_from_fn`), the same producer work as the bare variant.
        points: usize,
    },
}

enum Rx {
    Clock(Subscriber<Clock>),
    Cloud {
        subscriber: CloudSubscriber,
        points: usize,
    },
}

impl Rx {
    fn open(bus: &Bus, topics: &Topics, payload: Payload) -> Result<Rx> {
        Ok(match payload {
            Payload::Clock => Rx::Clock(bus.subscriber(&topics.clock())?),
            Payload::Cloud { points } => Rx::Cloud {
                subscriber: bus.cloud_subscriber(&topics.cloud(0))?,
                points,
            },
        })
    }

    fn listener(&self) -> &Listener {
        match self {
            Rx::Clock(s) => s.listener(),
            Rx::Cloud { subscriber, .. } => subscriber.listener(),
        }
    }

    /// Receives and checks every pending message.
    fn drain(&self, on: &mut dyn FnMut(u64) -> Result<()>) -> Result<usize> {
        let mut n = 0;
        match self {
            Rx::Clock(s) => {
                while let Some(c) = s.receive()? {
                    on(payload::check_clock(&c)?)?;
                    n += 1;
                }
            }
            Rx::Cloud { subscriber, points } => loop {
                let mut checked = None;
                let got = subscriber.receive_with(|h, pts| {
                    checked = Some(payload::check_cloud_points(h, pts, *points));
                })?;
                match checked {
                    Some(id) if got => on(id?)?,
                    _ => break,
                }
                n += 1;
            },
        }
        Ok(n)
    }
}

impl Tx {
    fn open(bus: &Bus, topics: &Topics, payload: Payload) -> Result<Tx> {
        Ok(match payload {
            Payload::Clock => Tx::Clock(bus.publisher(&topics.clock())?),
            Payload::Cloud { points } => Tx::Cloud {
                publisher: bus.cloud_publisher(&topics.cloud(0))?,
                points,
            },
        })
    }
}

struct AviaryEndpoint<'a> {
    tx: Tx,
    rx: &'a Rx,
    waiter: Waiter<'a>,
}

impl Endpoint for AviaryEndpoint<'_> {
    fn send(&mut self, id: u64) -> Result<()> {
        match &mut self.tx {
            Tx::Clock(p) => p.publish(payload::clock(id))?,
            Tx::Cloud { publisher, points } => {
                publisher.publish_from_fn(payload::cloud_header(id, *points), *points, |i| {
                    let [x, y, z] = payload::point(i, id);
                    Point { x, y, z }
                })?;
            }
        }
        Ok(())
    }

    fn receive(&mut self, on: &mut dyn FnMut(u64) -> Result<()>) -> Result<usize> {
        match self.waiter.wait(TIMEOUT)? {
            WaitOutcome::Notified => self.rx.drain(on),
            WaitOutcome::TimedOut => bail!("no message within {TIMEOUT:?} (lost)"),
            WaitOutcome::Terminate => bail!("interrupted"),
        }
    }
}

/// Runs `f` with this side's Aviary endpoint; `ready` is called once its ports exist.
pub fn with_endpoint(
    spec: &Spec,
    ready: &mut dyn FnMut() -> Result<()>,
    f: &mut dyn FnMut(&mut dyn Endpoint) -> Result<()>,
) -> Result<()> {
    let scenario = scenario_for(spec.payload.points().max(1)).context("benchmark scenario")?;
    // Each direction gets its own single-publisher topics: the forward ones in the
    // run's name, the return ones under a derived name (same bus, same namespace).
    let forward = Topics::new(&spec.run, &scenario);
    let back = Topics::new(&RunName::new(&format!("{}-back", spec.run))?, &scenario);
    let (role, tx_topics, rx_topics) = match spec.side {
        Side::Driver => ("hop-driver", &forward, &back),
        Side::Peer => ("hop-peer", &back, &forward),
    };
    let bus = Bus::open(&spec.run, role)?;
    // Listener (inside the subscriber) before anything can notify it.
    let rx = Rx::open(&bus, rx_topics, spec.rx())?;
    let tx = Tx::open(&bus, tx_topics, spec.tx())?;
    let ws = waitset()?;
    let waiter = Waiter::new(&ws, vec![rx.listener()])?;
    ready()?;
    let mut ep = AviaryEndpoint {
        tx,
        rx: &rx,
        waiter,
    };
    f(&mut ep)
}
