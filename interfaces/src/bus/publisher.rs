//! Typed publisher: stamps the sequence number, sends, notifies.

use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::prelude::*;

use super::{Bus, BusError, Ipc, Notifier};
use crate::msgs::Stamped;
use crate::topics::Topic;

/// Publisher of a fixed-size message topic. Every `publish` sets `header.seq` to the
/// next sequence number (0, 1, 2, …) and wakes the topic's listeners.
pub struct Publisher<T: std::fmt::Debug + ZeroCopySend + 'static> {
    inner: iceoryx2::port::publisher::Publisher<Ipc, T, ()>,
    notifier: Notifier,
    seq: u64,
    name: String,
}

impl<T> Publisher<T>
where
    T: Stamped + std::fmt::Debug + ZeroCopySend + Copy + 'static,
{
    pub(crate) fn open(bus: &Bus, topic: &Topic<T>) -> Result<Self, BusError> {
        let svc = bus.pubsub::<T>(&topic.name, &topic.qos)?;
        let inner = svc.publisher_builder().create().map_err(|e| match e {
            PublisherCreateError::ExceedsMaxSupportedPublishers => BusError::PublisherSlotTaken {
                topic: topic.name.clone(),
                slots: topic.qos.max_publishers,
            },
            e => BusError::port("create publisher", &topic.name, format!("{e:?}")),
        })?;
        let notifier = bus
            .event_service(&topic.name, &topic.qos)?
            .notifier_builder()
            .create()
            .map_err(|e| BusError::port("create notifier", &topic.name, format!("{e:?}")))?;
        Ok(Publisher {
            inner,
            notifier,
            seq: 0,
            name: topic.name.clone(),
        })
    }

    /// Publishes `msg` (its `header.seq` is overwritten) and notifies listeners.
    pub fn publish(&mut self, mut msg: T) -> Result<(), BusError> {
        msg.header_mut().seq = self.seq;
        self.publish_verbatim(msg)
    }

    /// Publishes `msg` as it is, `header.seq` included (replay of a recording), and
    /// notifies listeners.
    pub fn publish_verbatim(&mut self, msg: T) -> Result<(), BusError> {
        self.seq = msg.header().seq + 1;
        self.inner
            .send_copy(msg)
            .map_err(|e| BusError::port("send", &self.name, format!("{e:?}")))?;
        self.notifier
            .notify()
            .map_err(|e| BusError::port("notify", &self.name, format!("{e:?}")))?;
        Ok(())
    }

    /// Messages published so far.
    pub fn sent(&self) -> u64 {
        self.seq
    }

    pub fn topic_name(&self) -> &str {
        &self.name
    }
}
