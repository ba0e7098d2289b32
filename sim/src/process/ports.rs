//! Every port of the sim process: the lockstep inputs it waits on (commands,
//! perceptions, references, acknowledgements), what it publishes (clock, states,
//! clouds, events, statistics), and the supervisor's start signal.

use aviary_interfaces::bus::{
    Bus, BusError, CloudPublisher, Listener, ProcessContext, Publisher, SliceData, SlicePublisher,
    SliceSubscriber, Subscriber,
};
use aviary_interfaces::msgs::{
    Ack, AgentState, Clock, Event, RunStats, Stamped, State, SwarmHeader,
};
use aviary_interfaces::swarm_join::{SliceElement, SwarmJoin};
use aviary_interfaces::topics::{Scope, TopicKind, TopicSpec, Topics, TABLE};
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
    }, slice _E, _H => Err(BusError::Config {
        run: t.run.to_string(),
        detail: format!("{} is a slice topic: not a per-vehicle lockstep output", spec.pattern),
    }))
}

/// A swarm lockstep output (`swarm/acceleration`): the parts of every consensus
/// process, validated by a [`SwarmJoin`]; each agent's element counts for its frame
/// in the [`Progress`] as its part arrives, and the newest is kept to apply.
pub trait SwarmPort {
    fn listener(&self) -> &Listener;
    /// Receives every pending part into `progress`.
    fn drain(&self, progress: &mut Progress) -> Result<(), BusError>;
    /// Applies agent `v`'s newest pending command (`None`: nothing pending).
    fn apply_pending(&self, v: usize, vehicle: &mut SimVehicle)
        -> Option<Result<(), CommandError>>;
}

struct TypedSwarmPort<E: SliceData> {
    kind: TopicKind,
    sub: SliceSubscriber<E, SwarmHeader>,
    join: std::cell::RefCell<SwarmJoin<E>>,
    pending: std::cell::RefCell<Vec<Option<E>>>,
    run: String,
}

impl<E: SliceData + SliceElement> SwarmPort for TypedSwarmPort<E> {
    fn listener(&self) -> &Listener {
        self.sub.listener()
    }

    fn drain(&self, progress: &mut Progress) -> Result<(), BusError> {
        loop {
            let mut res = Ok(());
            let got = self.sub.receive_with(|h, elements| {
                res = self.join.borrow_mut().push(h, elements).map(|_| ());
                if res.is_ok() {
                    let mut pending = self.pending.borrow_mut();
                    for (i, e) in elements.iter().enumerate() {
                        let v = (h.first as usize) + i;
                        progress.observe(self.kind, v, h.header.frame);
                        if let Some(slot) = pending.get_mut(v) {
                            *slot = Some(*e);
                        }
                    }
                }
            })?;
            res.map_err(|e| BusError::Config {
                run: self.run.clone(),
                detail: format!("{}: {e}", self.sub.name()),
            })?;
            if !got {
                return Ok(());
            }
        }
    }

    fn apply_pending(
        &self,
        v: usize,
        vehicle: &mut SimVehicle,
    ) -> Option<Result<(), CommandError>> {
        let m = self.pending.borrow_mut().get_mut(v)?.take()?;
        Some(vehicle.apply_command(&m))
    }
}

/// The port of swarm row `spec`.
fn open_swarm_port(
    bus: &Bus,
    t: &Topics,
    spec: &'static TopicSpec,
    max_lag: u64,
) -> Result<Box<dyn SwarmPort>, BusError> {
    aviary_interfaces::with_message_type!(spec.kind, _T => Err(BusError::Config {
        run: t.run.to_string(),
        detail: format!("{} is not a slice topic", spec.pattern),
    }), slice E, H => {
        let topic = t.of_spec::<aviary_interfaces::topics::Slice<E, SwarmHeader>>(spec, None, None);
        let _: Option<H> = None;
        let sub = bus.slice_subscriber(&topic)?;
        let n = t.vehicles();
        Ok(Box::new(TypedSwarmPort::<E> {
            kind: spec.kind,
            sub,
            join: std::cell::RefCell::new(SwarmJoin::new(n, max_lag as usize + 16)),
            pending: std::cell::RefCell::new(vec![None; n as usize]),
            run: t.run.to_string(),
        }) as Box<dyn SwarmPort>)
    })
}

/// What the sim waits for before integrating a frame.
pub struct Inputs {
    /// Per vehicle, its per-vehicle lockstep outputs in chain order; the last is its
    /// command unless the vehicle is commanded through a swarm row.
    pub outputs: Vec<Vec<Box<dyn OutputPort>>>,
    /// The swarm lockstep outputs (one port serves every agent).
    pub swarm: Vec<Box<dyn SwarmPort>>,
    /// Per vehicle, the index in `swarm` of its command port, if it is a swarm row.
    swarm_command: Vec<Option<usize>>,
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
    /// Per vehicle (`None` for swarm agents: their state is in `swarm_state`).
    pub states: Vec<Option<Publisher<State>>>,
    /// Per vehicle (`None` for swarm agents, which have no cloud).
    pub clouds: Vec<Option<CloudPublisher>>,
    /// Per vehicle (`None` for swarm agents: their events go on the run's topic).
    pub events: Vec<Option<Publisher<Event>>>,
    /// Every agent's state in one slice (swarm runs).
    pub swarm_state: Option<SlicePublisher<AgentState, SwarmHeader>>,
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
        let max_lag = ctx.scenario.lockstep.max_lag_frames;
        let swarm_specs: Vec<&'static TopicSpec> = TABLE
            .iter()
            .filter(|s| s.lockstep_output && s.scope == Scope::Swarm && t.exists(s))
            .collect();
        let swarm_command = (0..n)
            .map(|v| {
                t.command_spec(v)
                    .filter(|c| c.scope == Scope::Swarm)
                    .and_then(|c| swarm_specs.iter().position(|s| s.kind == c.kind))
            })
            .collect();
        let inputs = Inputs {
            outputs: (0..n)
                .map(|v| {
                    let specs: Vec<_> = t.lockstep_outputs(v).collect();
                    let last = specs.len().saturating_sub(1);
                    specs
                        .into_iter()
                        .enumerate()
                        .filter(|(_, spec)| spec.scope == Scope::Vehicle)
                        .map(|(i, spec)| open_port(bus, t, spec, v, i == last))
                        .collect::<Result<Vec<_>, _>>()
                })
                .collect::<Result<_, _>>()?,
            swarm: swarm_specs
                .iter()
                .map(|spec| open_swarm_port(bus, t, spec, max_lag))
                .collect::<Result<_, _>>()?,
            swarm_command,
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
                .map(|v| {
                    t.vehicle_spec(TopicKind::State, v)
                        .map(|_| bus.publisher(&t.state(v)))
                        .transpose()
                })
                .collect::<Result<_, _>>()?,
            clouds: (0..n)
                .map(|v| {
                    t.vehicle_spec(TopicKind::Cloud, v)
                        .map(|_| bus.cloud_publisher(&t.cloud(v)))
                        .transpose()
                })
                .collect::<Result<_, _>>()?,
            events: (0..n)
                .map(|v| {
                    t.vehicle_spec(TopicKind::Events, v)
                        .map(|_| bus.publisher(&t.vehicle_events(v)))
                        .transpose()
                })
                .collect::<Result<_, _>>()?,
            swarm_state: t
                .exists(TopicKind::SwarmState.spec())
                .then(|| bus.slice_publisher(&t.swarm_state()))
                .transpose()?,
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
        listeners.extend(self.swarm.iter().map(|p| p.listener()));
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
        for p in &self.swarm {
            p.drain(progress)?;
        }
        Ok(())
    }

    /// Applies vehicle `v`'s pending command, if any.
    pub fn apply_pending(
        &self,
        v: usize,
        vehicle: &mut SimVehicle,
    ) -> Option<Result<(), CommandError>> {
        match self.swarm_command.get(v).copied().flatten() {
            Some(port) => self.swarm.get(port)?.apply_pending(v, vehicle),
            None => self.outputs.get(v)?.last()?.apply_pending(vehicle),
        }
    }
}

impl Outputs {
    /// Publishes each event on its vehicle's event topic (a swarm agent's on the
    /// run's), in order.
    pub fn publish_vehicle_events(&mut self, events: &[VehicleEvent]) -> Result<(), BusError> {
        for e in events {
            match self.events.get_mut(e.vehicle).and_then(Option::as_mut) {
                Some(p) => p.publish(e.event)?,
                None => self.run_events.publish(e.event)?,
            }
        }
        Ok(())
    }
}
