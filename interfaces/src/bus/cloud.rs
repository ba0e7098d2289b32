//! Point-cloud slice topic: `[Point]` payload with a `CloudHeader` user header.

use iceoryx2::prelude::*;

use super::{Bus, BusError, Ipc, Listener, Notifier};
use crate::msgs::{CloudHeader, Point};
use crate::topics::{Cloud, Topic};

type CloudService =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<Ipc, [Point], CloudHeader>;

fn cloud_service(bus: &Bus, topic: &Topic<Cloud>) -> Result<CloudService, BusError> {
    let name = ServiceName::new(&topic.name)
        .map_err(|e| BusError::port("name", &topic.name, format!("{e:?}")))?;
    let q = &topic.qos;
    bus.node()
        .service_builder(&name)
        .publish_subscribe::<[Point]>()
        .user_header::<CloudHeader>()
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

/// Publisher of a vehicle's point clouds (zero-copy loan of a slice).
pub struct CloudPublisher {
    inner: iceoryx2::port::publisher::Publisher<Ipc, [Point], CloudHeader>,
    notifier: Notifier,
    seq: u64,
    max: usize,
    name: String,
}

impl CloudPublisher {
    pub(crate) fn open(bus: &Bus, topic: &Topic<Cloud>) -> Result<Self, BusError> {
        let inner = cloud_service(bus, topic)?
            .publisher_builder()
            .initial_max_slice_len(topic.qos.max_slice_len.max(1))
            .create()
            .map_err(|e| BusError::port("create publisher", &topic.name, format!("{e:?}")))?;
        let notifier = bus
            .event_service(&topic.name, &topic.qos)?
            .notifier_builder()
            .create()
            .map_err(|e| BusError::port("create notifier", &topic.name, format!("{e:?}")))?;
        Ok(CloudPublisher {
            inner,
            notifier,
            seq: 0,
            max: topic.qos.max_slice_len.max(1),
            name: topic.name.clone(),
        })
    }

    /// Publishes `points` (sensor frame) under `header` (`header.header.seq` is set).
    pub fn publish(
        &mut self,
        mut header: CloudHeader,
        points: &[[f32; 3]],
    ) -> Result<(), BusError> {
        header.header.seq = self.seq;
        self.publish_verbatim(header, points)
    }

    /// Publishes `points` under `header` as it is, `seq` included (replay).
    pub fn publish_verbatim(
        &mut self,
        header: CloudHeader,
        points: &[[f32; 3]],
    ) -> Result<(), BusError> {
        self.send_from_fn(header, points.len(), |i| {
            let [x, y, z] = points[i];
            Point { x, y, z }
        })
    }

    /// Publishes `len` points produced by `point(i)` straight into the loaned shared
    /// memory — no intermediate buffer, for producers that generate their points —
    /// under `header` (`header.header.seq` is set).
    pub fn publish_from_fn(
        &mut self,
        mut header: CloudHeader,
        len: usize,
        point: impl FnMut(usize) -> Point,
    ) -> Result<(), BusError> {
        header.header.seq = self.seq;
        self.send_from_fn(header, len, point)
    }

    fn send_from_fn(
        &mut self,
        header: CloudHeader,
        len: usize,
        point: impl FnMut(usize) -> Point,
    ) -> Result<(), BusError> {
        if len > self.max {
            return Err(BusError::TooLarge {
                topic: self.name.clone(),
                len,
                max: self.max,
            });
        }
        self.seq = header.header.seq + 1;
        let mut sample = self
            .inner
            .loan_slice_uninit(len)
            .map_err(|e| BusError::port("loan", &self.name, format!("{e:?}")))?;
        *sample.user_header_mut() = header;
        let sample = sample.write_from_fn(point);
        sample
            .send()
            .map_err(|e| BusError::port("send", &self.name, format!("{e:?}")))?;
        self.notifier
            .notify()
            .map_err(|e| BusError::port("notify", &self.name, format!("{e:?}")))?;
        Ok(())
    }
}

/// Subscriber of a vehicle's point clouds; samples are read in place (zero-copy).
pub struct CloudSubscriber {
    inner: iceoryx2::port::subscriber::Subscriber<Ipc, [Point], CloudHeader>,
    listener: Listener,
    name: String,
}

impl CloudSubscriber {
    pub(crate) fn open(bus: &Bus, topic: &Topic<Cloud>) -> Result<Self, BusError> {
        let listener = bus
            .event_service(&topic.name, &topic.qos)?
            .listener_builder()
            .create()
            .map_err(|e| BusError::port("create listener", &topic.name, format!("{e:?}")))?;
        let inner = cloud_service(bus, topic)?
            .subscriber_builder()
            .buffer_size(topic.qos.buffer)
            .create()
            .map_err(|e| BusError::port("create subscriber", &topic.name, format!("{e:?}")))?;
        Ok(CloudSubscriber {
            inner,
            listener,
            name: topic.name.clone(),
        })
    }

    /// Calls `f(header, points)` for the next pending cloud, reading shared memory in
    /// place. Returns false when none is pending.
    pub fn receive_with(&self, f: impl FnOnce(&CloudHeader, &[Point])) -> Result<bool, BusError> {
        match self.inner.receive() {
            Ok(Some(sample)) => {
                f(sample.user_header(), sample.payload());
                Ok(true)
            }
            Ok(None) => Ok(false),
            Err(e) => Err(BusError::port("receive", &self.name, format!("{e:?}"))),
        }
    }

    pub fn listener(&self) -> &Listener {
        &self.listener
    }
}
