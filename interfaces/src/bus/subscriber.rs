//! Typed subscriber with its listener.

use iceoryx2::prelude::*;

use super::{Bus, BusError, Ipc, Listener};
use crate::topics::Topic;

/// Subscriber of a fixed-size message topic, with the listener a [`super::Waiter`]
/// blocks on.
pub struct Subscriber<T: std::fmt::Debug + ZeroCopySend + 'static> {
    inner: iceoryx2::port::subscriber::Subscriber<Ipc, T, ()>,
    listener: Listener,
    name: String,
}

impl<T> Subscriber<T>
where
    T: std::fmt::Debug + ZeroCopySend + Copy + 'static,
{
    pub(crate) fn open(bus: &Bus, topic: &Topic<T>) -> Result<Self, BusError> {
        // Listener first: a notification sent before a listener exists is lost.
        let listener = bus
            .event_service(&topic.name, &topic.qos)?
            .listener_builder()
            .create()
            .map_err(|e| BusError::port("create listener", &topic.name, format!("{e:?}")))?;
        let inner = bus
            .pubsub::<T>(&topic.name, &topic.qos)?
            .subscriber_builder()
            .buffer_size(topic.qos.buffer)
            .create()
            .map_err(|e| BusError::port("create subscriber", &topic.name, format!("{e:?}")))?;
        Ok(Subscriber {
            inner,
            listener,
            name: topic.name.clone(),
        })
    }

    /// The next message, copied out of shared memory; `None` when none is pending.
    pub fn receive(&self) -> Result<Option<T>, BusError> {
        match self.inner.receive() {
            Ok(Some(sample)) => Ok(Some(*sample.payload())),
            Ok(None) => Ok(None),
            Err(e) => Err(BusError::port("receive", &self.name, format!("{e:?}"))),
        }
    }

    /// The next message with the unique id of the publisher that sent it (sequence
    /// numbers count per publisher).
    pub fn receive_with_origin(&self) -> Result<Option<(T, u128)>, BusError> {
        match self.inner.receive() {
            Ok(Some(sample)) => Ok(Some((*sample.payload(), sample.origin().value()))),
            Ok(None) => Ok(None),
            Err(e) => Err(BusError::port("receive", &self.name, format!("{e:?}"))),
        }
    }

    /// Every pending message, in order.
    pub fn drain(&self, mut f: impl FnMut(T)) -> Result<usize, BusError> {
        let mut n = 0;
        while let Some(m) = self.receive()? {
            f(m);
            n += 1;
        }
        Ok(n)
    }

    pub fn listener(&self) -> &Listener {
        &self.listener
    }

    pub fn topic_name(&self) -> &str {
        &self.name
    }
}
