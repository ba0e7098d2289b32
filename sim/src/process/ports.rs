//! Every port of the sim process: the lockstep inputs it waits on (commands,
//! perceptions, references, acknowledgements), what it publishes (clock, states,
//! clouds, events, statistics), and the supervisor's start signal.

use aviary_interfaces::bus::{
    Bus, BusError, CloudPublisher, Listener, ProcessContext, Publisher, Subscriber,
};
use aviary_interfaces::msgs::{Ack, Clock, Event, RunStats, Stamped, State};
use aviary_interfaces::topics::{TopicKind, TopicSpec, Topics};
use aviary_interfaces::zero_copy::ZeroCopySend;
use aviary_sim::frame_events::VehicleEvent;
use aviary_sim::lockstep::Progress;
use aviary_sim::models::CommandError;
use aviary_sim::vehicle::SimVehicle;

/// One lockstep output the sim subscribes to for one vehicle (a row of the topic
/// table that applies to it): its frames go into the [`Progress`]; the vehicle's
/// command row (the last of its chain) also keeps the newest message to apply.
pub trait OutputPort {
    fn listener(&self) -> &Listener;
    /// Receives everything pending into `progress` (vehicle `v`).
    fn drain(&self, progress: &mut Progress, v: usize) -> Result<(), BusError>;
    /// Applies the newest pending command to `vehicle` (`None`: nothing pending).
    fn apply_pending(&self, vehicle: &mut SimVehicle) -> Option<Result<(), CommandError>>;
}

/// An [`OutputPort`] of message type `T`.
struct TypedPort<T: std::fmt::Debug + ZeroCopySend + Copy + 'static> {
    kind: TopicKind,
    sub: Subscriber<T>,
    /// Keep the newest message (the command row).
    keep: bool,
    /// A cell: the lockstep's waiter borrows the listeners while ports drain.
    pending: std::cell::Cell<Option<T>>,
}

impl<T> OutputPort for TypedPort<T>
where
    T: std::fmt::Debug + ZeroCopySend + Copy + Stamped + 'static,
{
    fn listener(&self) -> &Listener {
        self.sub.listener()
    }

    fn drain(&self, progress: &mut Progress, v: usize) -> Result<(), BusError> {
        let (kind, keep, pending) = (self.kind, self.keep, &self.pending);
        self.sub.drain(|m| {
            progress.observe(kind, v, m.header().frame);
            if keep {
                pending.set(Some(m));
            }
        })?;
        Ok(())
    }

    fn apply_pending(&self, vehicle: &mut SimVehicle) -> Option<Result<(), CommandError>> {
        let m = self.pending.take()?;
        Some(vehicle.apply_command(&m))
    }
}

/// The port of row `spec` for vehicle `v`.
fn open_port(
    bus: &Bus,
    t: &Topics,
    spec: &'static TopicSpec,
    v: u32,
    keep: bool,
) -> Result<Box<dyn OutputPort>, BusError> {
    aviary_interfaces::with_message_type!(spec.kind, T => {
        let sub = bus.subscriber(&t.of_spec::<T>(spec, Some(v), None))?;
        Ok(Box::new(TypedPort::<T> { kind: spec.kind, sub, keep, pending: Default::default() }) as Box<dyn OutputPort>)
    }, slice => Err(BusError::Config {
        run: t.run.to_string(),
        detail: format!("clouds ({}) cannot be a lockstep output", spec.pattern),
    }))
}

/// What the sim waits for before integrating a frame.
pub struct Inputs {
    /// Per vehicle, its lockstep outputs in chain order; the last is its command.
    pub outputs: Vec<Vec<Box<dyn OutputPort>>>,
    /// The recorder's clock acknowledgements.
    pub recorder_ack: Subscriber<Ack>,
    /// Per custom lockstep participant, in the topics' order.
    pub participant_acks: Vec<Subscriber<Ack>>,
}

/// What the sim publishes.
pub struct Outputs {
    pub clock: Publisher<Clock>,
    pub run_events: Publisher<Event>,
    pub stats: Publisher<RunStats>,
    /// Per vehicle.
    pub states: Vec<Publisher<State>>,
    /// Per vehicle.
    pub clouds: Vec<CloudPublisher>,
    /// Per vehicle.
    pub events: Vec<Publisher<Event>>,
}

/// The sim's ports.
pub struct Ports {
    pub inputs: Inputs,
    pub outputs: Outputs,
    /// The supervisor's go (every process has its ports).
    pub start: Listener,
}

impl Ports {
    /// Opens every port for `n` vehicles: the inputs and the start listener first, so
    /// they exist before anyone can publish to them.
    pub fn open(ctx: &ProcessContext, n: u32) -> Result<Ports, BusError> {
        let (bus, t) = (&ctx.bus, &ctx.topics);
        let inputs = Inputs {
            outputs: (0..n)
                .map(|v| {
                    let specs: Vec<_> = t.lockstep_outputs(v).collect();
                    let last = specs.len().saturating_sub(1);
                    specs
                        .into_iter()
                        .enumerate()
                        .map(|(i, spec)| open_port(bus, t, spec, v, i == last))
                        .collect::<Result<Vec<_>, _>>()
                })
                .collect::<Result<_, _>>()?,
            recorder_ack: bus.subscriber(&t.recorder_ack())?,
            participant_acks: t
                .participants()
                .iter()
                .map(|name| bus.subscriber(&t.process_ack(name)))
                .collect::<Result<_, _>>()?,
        };
        let start = bus.listener(&t.start_event())?;
        let outputs = Outputs {
            clock: bus.publisher(&t.clock())?,
            run_events: bus.publisher(&t.run_events())?,
            stats: bus.publisher(&t.stats())?,
            states: (0..n)
                .map(|v| bus.publisher(&t.state(v)))
                .collect::<Result<_, _>>()?,
            clouds: (0..n)
                .map(|v| bus.cloud_publisher(&t.cloud(v)))
                .collect::<Result<_, _>>()?,
            events: (0..n)
                .map(|v| bus.publisher(&t.vehicle_events(v)))
                .collect::<Result<_, _>>()?,
        };
        Ok(Ports {
            inputs,
            outputs,
            start,
        })
    }
}

impl Inputs {
    /// The listeners a lockstep wait blocks on: acknowledgements, then every
    /// vehicle's lockstep outputs.
    pub fn listeners(&self) -> Vec<&Listener> {
        let mut listeners = vec![self.recorder_ack.listener()];
        listeners.extend(self.participant_acks.iter().map(|s| s.listener()));
        for ports in &self.outputs {
            listeners.extend(ports.iter().map(|p| p.listener()));
        }
        listeners
    }

    /// Receives everything pending into `progress`; the newest command of each vehicle
    /// is kept by its port (applied, and validated, before integrating).
    pub fn drain(&self, progress: &mut Progress) -> Result<(), BusError> {
        self.recorder_ack
            .drain(|a| progress.recorder = Some(a.header.frame))?;
        for (i, p) in self.participant_acks.iter().enumerate() {
            p.drain(|a| progress.participants[i] = Some(a.header.frame))?;
        }
        for (v, ports) in self.outputs.iter().enumerate() {
            for p in ports {
                p.drain(progress, v)?;
            }
        }
        Ok(())
    }

    /// Applies vehicle `v`'s pending command, if any.
    pub fn apply_pending(
        &self,
        v: usize,
        vehicle: &mut SimVehicle,
    ) -> Option<Result<(), CommandError>> {
        self.outputs.get(v)?.last()?.apply_pending(vehicle)
    }
}

impl Outputs {
    /// Publishes each event on its vehicle's event topic, in order.
    pub fn publish_vehicle_events(&mut self, events: &[VehicleEvent]) -> Result<(), BusError> {
        for e in events {
            self.events[e.vehicle].publish(e.event)?;
        }
        Ok(())
    }
}
