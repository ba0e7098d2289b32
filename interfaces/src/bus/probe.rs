//! Type-erased access for tools (`aviary topic list/echo/hz`): list a run's topics with
//! their types and port counts, and subscribe to any topic as raw bytes, taking the
//! type from the service itself (never creating a service with a guessed type). The
//! bytes are decoded with the message schemas.

use iceoryx2::prelude::*;
use iceoryx2::service::marker::{CustomHeaderMarker, CustomPayloadMarker};
use iceoryx2::service::static_config::message_type_details::{TypeDetail, TypeVariant};
use iceoryx2::service::static_config::messaging_pattern::MessagingPattern as StaticPattern;

use super::{Bus, BusError, Ipc, Listener};

/// One publish-subscribe service of a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// Full service name (`aviary/<run>/v0/state`).
    pub name: String,
    /// iceoryx2 payload type name (element type for slices).
    pub type_name: String,
    /// Payload is a slice (`[Point]`).
    pub slice: bool,
    /// User header type name (`()` when none).
    pub user_header: String,
    pub publishers: usize,
    pub subscribers: usize,
    pub max_publishers: usize,
    pub max_subscribers: usize,
}

type RawService = iceoryx2::service::port_factory::publish_subscribe::PortFactory<
    Ipc,
    [CustomPayloadMarker],
    CustomHeaderMarker,
>;

fn type_details(bus: &Bus, name: &str) -> Result<(TypeDetail, TypeDetail), BusError> {
    let service = Bus::service_name(name)?;
    let details = <Ipc as iceoryx2::service::Service>::details(
        &service,
        bus.node().config(),
        MessagingPattern::PublishSubscribe,
    )
    .map_err(|e| BusError::port("service details", name, format!("{e:?}")))?
    .ok_or_else(|| BusError::NoSuchTopic {
        topic: name.to_string(),
    })?;
    let t = *details
        .static_details
        .publish_subscribe()
        .message_type_details();
    Ok((t.payload, t.user_header))
}

fn open_raw(bus: &Bus, name: &str) -> Result<(RawService, TypeDetail, TypeDetail), BusError> {
    let (payload, header) = type_details(bus, name)?;
    let service = Bus::service_name(name)?;
    // SAFETY: the type details are the service's own (read from its static config), so
    // the bytes we map are exactly what its publishers write; we only read them.
    let svc = unsafe {
        bus.node()
            .service_builder(&service)
            .publish_subscribe::<[CustomPayloadMarker]>()
            .user_header::<CustomHeaderMarker>()
            .__internal_set_payload_type_details(&payload)
            .__internal_set_user_header_type_details(&header)
            .open()
    }
    .map_err(|e| BusError::port("open service", name, format!("{e:?}")))?;
    Ok((svc, payload, header))
}

/// Every publish-subscribe topic of the bus's run, sorted by name.
pub fn list_topics(bus: &Bus) -> Result<Vec<TopicInfo>, BusError> {
    let mut names = Vec::new();
    <Ipc as iceoryx2::service::Service>::list(bus.node().config(), |svc| {
        if let StaticPattern::PublishSubscribe(_) = svc.static_details.messaging_pattern() {
            names.push(svc.static_details.name().to_string());
        }
        CallbackProgression::Continue
    })
    .map_err(|e| BusError::port("list services", "", format!("{e:?}")))?;
    names.sort();
    let mut out = Vec::new();
    for name in names {
        // A service may vanish between listing and opening (its run ended).
        let Ok((svc, payload, header)) = open_raw(bus, &name) else {
            continue;
        };
        let sc = svc.static_config();
        let dc = svc.dynamic_config();
        out.push(TopicInfo {
            name,
            type_name: payload.type_name().to_string(),
            slice: payload.variant() == TypeVariant::Dynamic,
            user_header: header.type_name().to_string(),
            publishers: dc.number_of_publishers(),
            subscribers: dc.number_of_subscribers(),
            max_publishers: sc.max_publishers(),
            max_subscribers: sc.max_subscribers(),
        });
    }
    Ok(out)
}

/// A subscriber of any topic that hands out raw bytes (zero-copy, read in place), with
/// the listener of the topic's companion event service.
pub struct RawSubscriber {
    inner: iceoryx2::port::subscriber::Subscriber<Ipc, [CustomPayloadMarker], CustomHeaderMarker>,
    listener: Listener,
    /// Size of one payload element (the whole message for fixed-size topics).
    pub element_size: usize,
    pub header_size: usize,
    pub type_name: String,
    /// iceoryx2 type name of the user header (`()` for fixed-size topics).
    pub header_type_name: String,
    pub slice: bool,
    name: String,
}

impl RawSubscriber {
    /// Opens existing topic `name` (full service name) with the largest buffer it
    /// allows.
    pub fn open(bus: &Bus, name: &str) -> Result<Self, BusError> {
        let (svc, payload, header) = open_raw(bus, name)?;
        let event = bus
            .node()
            .service_builder(&Bus::service_name(name)?)
            .event()
            .open()
            .map_err(|e| BusError::port("open event service", name, format!("{e:?}")))?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(|e| BusError::port("create listener", name, format!("{e:?}")))?;
        let buffer = svc.static_config().subscriber_max_buffer_size();
        let inner = svc
            .subscriber_builder()
            .buffer_size(buffer)
            .create()
            .map_err(|e| BusError::port("create subscriber", name, format!("{e:?}")))?;
        Ok(RawSubscriber {
            inner,
            listener,
            element_size: payload.size(),
            header_size: header.size(),
            type_name: payload.type_name().to_string(),
            header_type_name: header.type_name().to_string(),
            slice: payload.variant() == TypeVariant::Dynamic,
            name: name.to_string(),
        })
    }

    /// Calls `f(user_header_bytes, payload_bytes)` for the next pending sample, read
    /// in place. Returns false when none is pending.
    pub fn receive_with(&self, f: impl FnOnce(&[u8], &[u8])) -> Result<bool, BusError> {
        match self.inner.receive() {
            Ok(Some(sample)) => {
                let p = sample.payload();
                // SAFETY: `CustomPayloadMarker` is one byte; the slice spans the
                // sample's payload bytes.
                let payload: &[u8] =
                    unsafe { core::slice::from_raw_parts(p.as_ptr().cast::<u8>(), p.len()) };
                // SAFETY: the user header is `header_size` bytes (from the service's
                // type details) starting at the marker's address.
                let header: &[u8] = unsafe {
                    core::slice::from_raw_parts(
                        (sample.user_header() as *const CustomHeaderMarker).cast::<u8>(),
                        self.header_size,
                    )
                };
                f(header, payload);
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
