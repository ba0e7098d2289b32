//! Every port of the sim process: the lockstep inputs it waits on (commands,
//! perceptions, references, acknowledgements), what it publishes (clock, states,
//! clouds, events, statistics), and the supervisor's start signal.

use aviary_interfaces::bus::{
    BusError, CloudPublisher, Listener, ProcessContext, Publisher, Subscriber,
};
use aviary_interfaces::msgs::{
    Ack, AttitudeThrust, Clock, Event, Perception, RunStats, State, TrajectoryReference,
};
use aviary_interfaces::topics::TopicKind;
use aviary_sim::frame_events::VehicleEvent;
use aviary_sim::lockstep::Progress;

/// What the sim waits for before integrating a frame.
pub struct Inputs {
    /// Per vehicle.
    pub commands: Vec<Subscriber<AttitudeThrust>>,
    /// Per vehicle.
    pub perceptions: Vec<Subscriber<Perception>>,
    /// Per vehicle.
    pub references: Vec<Subscriber<TrajectoryReference>>,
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
            commands: (0..n)
                .map(|v| bus.subscriber(&t.command(v)))
                .collect::<Result<_, _>>()?,
            perceptions: (0..n)
                .map(|v| bus.subscriber(&t.perception(v)))
                .collect::<Result<_, _>>()?,
            references: (0..n)
                .map(|v| bus.subscriber(&t.reference(v)))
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
    /// The listeners a lockstep wait blocks on: acknowledgements, then commands,
    /// perceptions and references.
    pub fn listeners(&self) -> Vec<&Listener> {
        let mut listeners = vec![self.recorder_ack.listener()];
        listeners.extend(self.participant_acks.iter().map(|s| s.listener()));
        listeners.extend(self.commands.iter().map(|s| s.listener()));
        listeners.extend(self.perceptions.iter().map(|s| s.listener()));
        listeners.extend(self.references.iter().map(|s| s.listener()));
        listeners
    }

    /// Receives everything pending into `progress`; the newest command of each vehicle
    /// replaces its entry of `pending` (applied, and validated, before integrating).
    pub fn drain(
        &self,
        progress: &mut Progress,
        pending: &mut [Option<AttitudeThrust>],
    ) -> Result<(), BusError> {
        self.recorder_ack
            .drain(|a| progress.recorder = Some(a.header.frame))?;
        for (i, p) in self.participant_acks.iter().enumerate() {
            p.drain(|a| progress.participants[i] = Some(a.header.frame))?;
        }
        for (v, pending) in pending.iter_mut().enumerate() {
            self.perceptions[v]
                .drain(|m| progress.observe(TopicKind::Perception, v, m.header.frame))?;
            self.references[v]
                .drain(|m| progress.observe(TopicKind::Reference, v, m.header.frame))?;
            self.commands[v].drain(|m| {
                progress.observe(TopicKind::Command, v, m.header.frame);
                *pending = Some(m);
            })?;
        }
        Ok(())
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
