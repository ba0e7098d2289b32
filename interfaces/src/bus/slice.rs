//! Slice topics: a `[E]` payload with an `H` user header, loaned zero-copy. The point
//! cloud (`[Point]` + `CloudHeader`) and the swarm topics (`[AgentState]`, `[Beacon]`,
//! … + `SwarmHeader`) are instances; one generic publisher and subscriber serve all.

use iceoryx2::prelude::*;

use super::{Bus, BusError, Ipc, Listener, Notifier};
use crate::msgs::{CloudHeader, Point, Stamped};
use crate::topics::{Slice, Topic};

/// What a slice element or user header must be: plain shared-memory data.
pub trait SliceData: std::fmt::Debug + ZeroCopySend + Copy + Default + 'static {}
impl<T: std::fmt::Debug + ZeroCopySend + Copy + Default + 'static> SliceData for T {}

type SliceService<E, H> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<Ipc, [E], H>;

fn slice_service<E: SliceData, H: SliceData>(
    bus: &Bus,
    topic: &Topic<Slice<E, H>>,
) -> Result<SliceService<E, H>, BusError> {
    let name = ServiceName::new(&topic.name)
        .map_err(|e| BusError::port("name", &topic.name, format!("{e:?}")))?;
    let q = &topic.qos;
    bus.node()
        .service_builder(&name)
        .publish_subscribe::<[E]>()
        .user_header::<H>()
        .max_publishers(q.max_publishers)
        .max_subscribers(q.max_subscribers)
        .subscriber_max_buffer_size(q.buffer)
        .subscriber_max_borrowed_samples(2)
        .history_size(0)
        .max_nodes(q.max_nodes)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(|e| BusError::port("open service", &topic.name, format!("{e:?}")))
}

/// Publisher of a slice topic (zero-copy loan of a slice).
pub struct SlicePublisher<E: SliceData, H: SliceData> {
    inner: iceoryx2::port::publisher::Publisher<Ipc, [E], H>,
    notifier: Notifier,
    seq: u64,
    max: usize,
    name: String,
}

/// Publisher of a vehicle's point clouds.
pub type CloudPublisher = SlicePublisher<Point, CloudHeader>;

impl<E: SliceData, H: SliceData + Stamped> SlicePublisher<E, H> {
    pub(crate) fn open(bus: &Bus, topic: &Topic<Slice<E, H>>) -> Result<Self, BusError> {
        let inner = slice_service(bus, topic)?
            .publisher_builder()
            .initial_max_slice_len(topic.qos.max_slice_len.max(1))
            .create()
            .map_err(|e| BusError::port("create publisher", &topic.name, format!("{e:?}")))?;
        let notifier = bus
            .event_service(&topic.name, &topic.qos)?
            .notifier_builder()
            .create()
            .map_err(|e| BusError::port("create notifier", &topic.name, format!("{e:?}")))?;
        Ok(SlicePublisher {
            inner,
            notifier,
            seq: 0,
            max: topic.qos.max_slice_len.max(1),
            name: topic.name.clone(),
        })
    }

    /// Publishes `elements` under `header` (its `seq` is set).
    pub fn send(&mut self, mut header: H, elements: &[E]) -> Result<(), BusError> {
        header.header_mut().seq = self.seq;
        self.send_verbatim(header, elements)
    }

    /// Publishes `elements` under `header` as it is, `seq` included (replay).
    pub fn send_verbatim(&mut self, header: H, elements: &[E]) -> Result<(), BusError> {
        self.send_fn(header, elements.len(), |i| elements[i])
    }

    /// Publishes `len` elements produced by `element(i)` straight into the loaned
    /// shared memory — no intermediate buffer — under `header` (its `seq` is set).
    pub fn send_from_fn(
        &mut self,
        mut header: H,
        len: usize,
        element: impl FnMut(usize) -> E,
    ) -> Result<(), BusError> {
        header.header_mut().seq = self.seq;
        self.send_fn(header, len, element)
    }

    fn send_fn(
        &mut self,
        header: H,
        len: usize,
        element: impl FnMut(usize) -> E,
    ) -> Result<(), BusError> {
        if len > self.max {
            return Err(BusError::TooLarge {
                topic: self.name.clone(),
                len,
                max: self.max,
            });
        }
        self.seq = header.header().seq + 1;
        let mut sample = self
            .inner
            .loan_slice_uninit(len)
            .map_err(|e| BusError::port("loan", &self.name, format!("{e:?}")))?;
        *sample.user_header_mut() = header;
        let sample = sample.write_from_fn(element);
        sample
            .send()
            .map_err(|e| BusError::port("send", &self.name, format!("{e:?}")))?;
        self.notifier
            .notify()
            .map_err(|e| BusError::port("notify", &self.name, format!("{e:?}")))?;
        Ok(())
    }
}

impl CloudPublisher {
    /// Publishes `points` (sensor frame) under `header` (`header.header.seq` is set).
    pub fn publish(&mut self, header: CloudHeader, points: &[[f32; 3]]) -> Result<(), BusError> {
        self.send_from_fn(header, points.len(), |i| {
            let [x, y, z] = points[i];
            Point { x, y, z }
        })
    }

    /// Publishes `points` under `header` as it is, `seq` included (replay).
    pub fn publish_verbatim(
        &mut self,
        header: CloudHeader,
        points: &[[f32; 3]],
    ) -> Result<(), BusError> {
        self.send_fn(header, points.len(), |i| {
            let [x, y, z] = points[i];
            Point { x, y, z }
        })
    }

    /// Publishes `len` points produced by `point(i)` straight into the loaned shared
    /// memory (see [`SlicePublisher::send_from_fn`]).
    pub fn publish_from_fn(
        &mut self,
        header: CloudHeader,
        len: usize,
        point: impl FnMut(usize) -> Point,
    ) -> Result<(), BusError> {
        self.send_from_fn(header, len, point)
    }
}

/// Subscriber of a slice topic; samples are read in place (zero-copy).
pub struct SliceSubscriber<E: SliceData, H: SliceData> {
    inner: iceoryx2::port::subscriber::Subscriber<Ipc, [E], H>,
    listener: Listener,
    name: String,
}

/// Subscriber of a vehicle's point clouds.
pub type CloudSubscriber = SliceSubscriber<Point, CloudHeader>;

impl<E: SliceData, H: SliceData> SliceSubscriber<E, H> {
    pub(crate) fn open(bus: &Bus, topic: &Topic<Slice<E, H>>) -> Result<Self, BusError> {
        let listener = bus
            .event_service(&topic.name, &topic.qos)?
            .listener_builder()
            .create()
            .map_err(|e| BusError::port("create listener", &topic.name, format!("{e:?}")))?;
        let inner = slice_service(bus, topic)?
            .subscriber_builder()
            .buffer_size(topic.qos.buffer)
            .create()
            .map_err(|e| BusError::port("create subscriber", &topic.name, format!("{e:?}")))?;
        Ok(SliceSubscriber {
            inner,
            listener,
            name: topic.name.clone(),
        })
    }

    /// Calls `f(header, elements)` for the next pending sample, reading shared memory
    /// in place. Returns false when none is pending.
    pub fn receive_with(&self, f: impl FnOnce(&H, &[E])) -> Result<bool, BusError> {
        match self.inner.receive() {
            Ok(Some(sample)) => {
                f(sample.user_header(), sample.payload());
                Ok(true)
            }
            Ok(None) => Ok(false),
            Err(e) => Err(BusError::port("receive", &self.name, format!("{e:?}"))),
        }
    }

    /// Like [`SliceSubscriber::receive_with`], with the publisher's id (a topic of
    /// several publishers numbers each one's samples on its own).
    pub fn receive_with_origin(&self, f: impl FnOnce(u128, &H, &[E])) -> Result<bool, BusError> {
        match self.inner.receive() {
            Ok(Some(sample)) => {
                f(
                    sample.origin().value(),
                    sample.user_header(),
                    sample.payload(),
                );
                Ok(true)
            }
            Ok(None) => Ok(false),
            Err(e) => Err(BusError::port("receive", &self.name, format!("{e:?}"))),
        }
    }

    pub fn listener(&self) -> &Listener {
        &self.listener
    }

    /// The topic's full name.
    pub fn name(&self) -> &str {
        &self.name
    }
}
