//! `aviary-view`: the live view. Subscribes to every recorded topic of a run (or of a
//! replay's namespace) and serves them over the Foxglove WebSocket protocol — the raw
//! channels byte for byte as the recorder writes them, and the Foxglove-native ones
//! (transforms, poses, point clouds, scene, log) converted from the same messages.
//!
//! An observer: it never acknowledges a frame, so the lockstep never waits for it.
//! Following the clock (`--follow-clock`, for `--realtime` runs and paced replays) it
//! wakes on every frame and forwards everything. Otherwise it wakes at
//! [`TICK`] and forwards what its subscriber buffers still hold: a lockstep run
//! outpaces any viewer, the buffers keep only their newest messages, and the view
//! counts and reports what it skipped.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use aviary_foxglove::FoxgloveConverter;
use aviary_interfaces::bus::iceoryx2::prelude::EventId;
use aviary_interfaces::bus::{
    exit_on_error, waitset, Bus, CloudSubscriber, SliceData, SliceSubscriber, Subscriber,
    WaitOutcome, Waiter,
};
use aviary_interfaces::msgs::{Clock, CloudHeader, Point, Stamped, SwarmHeader};
use aviary_interfaces::roles::Role;
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::swarm_join::{SliceElement, SwarmJoin};
use aviary_interfaces::topics::{AnyTopic, Cloud, Slice, TopicKind, Topics};
use aviary_interfaces::with_message_type;
use aviary_interfaces::zero_copy::{as_bytes, PlainOldDataWithoutPadding, ZeroCopySend};
use aviary_recorder::{encode_cloud_cdr, encode_slice_cdr, CDR_HEADER};
use aviary_view::drops::DropCounter;
use aviary_view::raw_channels::{raw_channel, MESSAGE_ENCODING, SCHEMA_ENCODING};
use clap::Parser;
use foxglove::websocket::{Capability, Status};
use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServer};

/// Wake-up period when not following the clock: a display rate.
const TICK: Duration = Duration::from_millis(33);
/// How often a lockstep view reports what it skipped.
const DROP_REPORT: Duration = Duration::from_secs(2);

#[derive(Parser)]
#[command(
    name = "aviary-view",
    about = "Serves a run's topics over the Foxglove WebSocket protocol"
)]
struct Args {
    /// Run namespace.
    #[arg(long)]
    run: String,
    /// The run's effective scenario.
    #[arg(long)]
    scenario: PathBuf,
    /// Listening address, IP:PORT (port 0: any free port; the one chosen is printed).
    #[arg(long, default_value = "127.0.0.1:8765")]
    addr: String,
    /// Wake on every clock frame (real-time runs, paced replays) instead of at a display rate.
    #[arg(long)]
    follow_clock: bool,
    /// Keep serving after the final clock (a looping replay): stop on SIGINT/SIGTERM.
    #[arg(long)]
    keep_serving: bool,
}

fn main() {
    exit_on_error("aviary-view", run());
}

/// One message as it came off the bus.
enum Incoming<'a> {
    Fixed {
        kind: TopicKind,
        vehicle: Option<u32>,
        stamp_ns: u64,
        seq: u64,
        origin: u128,
        /// The struct's bytes.
        bytes: &'a [u8],
    },
    Cloud {
        vehicle: u32,
        header: &'a CloudHeader,
        points: &'a [Point],
    },
    /// A swarm slice (its parts joined), CDR-encoded as recorded.
    Swarm {
        kind: TopicKind,
        stamp_ns: u64,
        seq: u64,
        origin: u128,
        cdr: &'a [u8],
    },
}

/// One subscribed topic.
trait Source {
    /// Hands every pending message to `f`.
    fn drain(&self, f: &mut dyn FnMut(Incoming<'_>) -> Result<()>) -> Result<()>;
}

struct Fixed<T: std::fmt::Debug + ZeroCopySend + 'static> {
    sub: Subscriber<T>,
    kind: TopicKind,
    vehicle: Option<u32>,
}

impl<T> Source for Fixed<T>
where
    T: Stamped + PlainOldDataWithoutPadding + std::fmt::Debug + ZeroCopySend + Copy + 'static,
{
    fn drain(&self, f: &mut dyn FnMut(Incoming<'_>) -> Result<()>) -> Result<()> {
        while let Some((msg, origin)) = self.sub.receive_with_origin()? {
            let h = *msg.header();
            f(Incoming::Fixed {
                kind: self.kind,
                vehicle: self.vehicle,
                stamp_ns: h.stamp_ns,
                seq: h.seq,
                origin,
                bytes: as_bytes(&msg),
            })?;
        }
        Ok(())
    }
}

struct CloudSource {
    sub: CloudSubscriber,
    vehicle: u32,
}

impl Source for CloudSource {
    fn drain(&self, f: &mut dyn FnMut(Incoming<'_>) -> Result<()>) -> Result<()> {
        loop {
            let mut res = Ok(());
            let got = self.sub.receive_with(|header, points| {
                res = f(Incoming::Cloud {
                    vehicle: self.vehicle,
                    header,
                    points,
                });
            })?;
            res?;
            if !got {
                return Ok(());
            }
        }
    }
}

/// A swarm slice topic: its parts joined into whole frames, as the recorder writes
/// them.
struct SwarmSource<E: SliceData> {
    sub: SliceSubscriber<E, SwarmHeader>,
    kind: TopicKind,
    join: std::cell::RefCell<SwarmJoin<E>>,
    buf: std::cell::RefCell<Vec<u8>>,
    joined: std::cell::Cell<u64>,
}

impl<E> Source for SwarmSource<E>
where
    E: SliceData + SliceElement + PlainOldDataWithoutPadding,
{
    fn drain(&self, f: &mut dyn FnMut(Incoming<'_>) -> Result<()>) -> Result<()> {
        loop {
            let mut res = Ok(());
            let got = self.sub.receive_with(|header, elements| {
                res = (|| -> Result<()> {
                    let Some((mut whole, all)) = self.join.borrow_mut().push(header, elements)?
                    else {
                        return Ok(());
                    };
                    whole.header.seq = self.joined.get();
                    self.joined.set(whole.header.seq + 1);
                    let mut buf = self.buf.borrow_mut();
                    encode_slice_cdr(&whole, &all, &mut buf);
                    f(Incoming::Swarm {
                        kind: self.kind,
                        stamp_ns: whole.header.stamp_ns,
                        seq: whole.header.seq,
                        origin: 0,
                        cdr: &buf,
                    })
                })();
            })?;
            res?;
            if !got {
                return Ok(());
            }
        }
    }
}

/// The subscription of a slice topic: clouds as clouds, swarm topics joined.
fn open_slice<E, H>(bus: &Bus, topic: &AnyTopic, agents: u32) -> Result<Box<dyn Source>>
where
    E: SliceData + SliceElement + PlainOldDataWithoutPadding,
    H: SliceData + 'static,
{
    let any: &dyn std::any::Any = &std::marker::PhantomData::<H>;
    if any.is::<std::marker::PhantomData<CloudHeader>>() {
        return Ok(Box::new(CloudSource {
            sub: bus.cloud_subscriber(&topic.typed::<Cloud>())?,
            vehicle: topic.vehicle.unwrap_or(0),
        }));
    }
    Ok(Box::new(SwarmSource::<E> {
        sub: bus.slice_subscriber(&topic.typed::<Slice<E, SwarmHeader>>())?,
        kind: topic.kind,
        join: std::cell::RefCell::new(SwarmJoin::new(agents, 1024)),
        buf: std::cell::RefCell::new(Vec::new()),
        joined: std::cell::Cell::new(0),
    }))
}

fn open(bus: &Bus, topic: &AnyTopic, agents: u32) -> Result<Box<dyn Source>> {
    with_message_type!(topic.kind, T => {
        Ok(Box::new(Fixed::<T> {
            sub: bus.subscriber(&topic.typed::<T>())?,
            kind: topic.kind,
            vehicle: topic.vehicle,
        }) as Box<dyn Source>)
    }, slice E, H => open_slice::<E, H>(bus, topic, agents))
}
/// A topic's raw channel on the server and its source on the bus.
struct Tapped {
    source: Box<dyn Source>,
    channel: Arc<RawChannel>,
    index: usize,
}

fn run() -> Result<()> {
    let args = Args::parse();
    let addr: SocketAddr = args
        .addr
        .parse()
        .with_context(|| format!("--addr `{}` is not an IP address and port", args.addr))?;
    let run = aviary_interfaces::topics::RunName::new(&args.run)?;
    let scenario = Scenario::from_file(&args.scenario)?;
    let topics = Topics::new(&run, &scenario);
    let bus = Bus::open(&run, Role::View.name()).context("opening the run's bus")?;
    let fox = Context::new();
    let clock: Subscriber<Clock> = bus.subscriber(&topics.clock())?;
    let mut tapped = Vec::new();
    let mut clock_channel = None;
    for (index, topic) in topics
        .all()
        .into_iter()
        .filter(|t| t.kind.spec().recorded)
        .enumerate()
    {
        let spec = raw_channel(&topic);
        let channel = fox
            .channel_builder(spec.topic.clone())
            .message_encoding(MESSAGE_ENCODING)
            .schema(Schema::new(
                spec.schema_name,
                SCHEMA_ENCODING,
                spec.schema_text.into_bytes(),
            ))
            .metadata(spec.metadata)
            .build_raw()
            .with_context(|| format!("advertising {}", topic.channel))?;
        if topic.kind == TopicKind::Clock {
            clock_channel = Some((channel, index));
            continue;
        }
        tapped.push(Tapped {
            source: open(&bus, &topic, topics.vehicles())?,
            channel,
            index,
        });
    }
    let (clock_channel, clock_index) = clock_channel.context("the run has no clock topic")?;
    // The Foxglove-native channels, converted from the same messages as the recorder's.
    let mut converter = FoxgloveConverter::new(&scenario);
    let fox_channels = converter
        .channels()
        .iter()
        .map(|c| {
            fox.channel_builder(c.topic.clone())
                .message_encoding(c.message_encoding.clone())
                .schema(Schema::new(
                    c.schema_name.clone(),
                    c.schema_encoding.clone(),
                    c.schema_data.clone(),
                ))
                .build_raw()
                .with_context(|| format!("advertising {}", c.topic))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut fox_out = |channel: usize, log_time: u64, data: &[u8]| -> Result<()> {
        if let Some(c) = fox_channels.get(channel) {
            c.log_with_meta(
                data,
                PartialMetadata {
                    log_time: Some(log_time),
                },
            );
        }
        Ok(())
    };

    let server = WebSocketServer::new()
        .name(format!("aviary run {run}"))
        .bind(addr.ip().to_string(), addr.port())
        .capabilities([Capability::Time])
        .context(&fox)
        .start_blocking()
        .map_err(|e| {
            anyhow::anyhow!(
                "cannot serve the Foxglove WebSocket protocol on {addr}: {e} (is another \
                 `--view` using port {}? choose another with --view HOST:PORT)",
                addr.port()
            )
        })?;
    eprintln!(
        "aviary-view: serving ws://{}:{} (open Foxglove → Open connection → Foxglove WebSocket)",
        addr.ip(),
        server.port()
    );

    let ws = waitset()?;
    // Following the clock: woken by each frame. Otherwise by a display-rate interval.
    let (listeners, _tick) = if args.follow_clock {
        (vec![clock.listener()], None)
    } else {
        let tick = ws
            .attach_interval(TICK)
            .map_err(|e| anyhow::anyhow!("attaching the view's tick: {e:?}"))?;
        (Vec::new(), Some(tick))
    };
    let waiter = Waiter::new(&ws, listeners)?;
    // Ready: every subscriber exists, so the run may start.
    bus.notifier(&topics.ready_event())?
        .notify_with_custom_event_id(EventId::new(Role::View.id()))
        .map_err(|e| anyhow::anyhow!("announcing readiness: {e:?}"))?;

    let mut drops = DropCounter::default();
    let mut buf = Vec::with_capacity(1 << 16);
    let mut last_report = Instant::now();
    let mut reported_drops = 0;
    loop {
        // Long timeout: the sim may legitimately be busy; liveness is the supervisor's.
        if waiter.wait(Duration::from_secs(3600))? == WaitOutcome::Terminate {
            break;
        }
        // Clock first, then everything published before it (the recorder's order).
        let mut final_frame = false;
        let mut latest = None;
        while let Some((c, origin)) = clock.receive_with_origin()? {
            drops.observe(clock_index, origin, c.header.seq);
            final_frame |= c.is_final();
            latest = Some(c.header.stamp_ns);
            log_fixed(&clock_channel, c.header.stamp_ns, as_bytes(&c), &mut buf);
            converter.message(
                TopicKind::Clock,
                None,
                c.header.stamp_ns,
                as_bytes(&c),
                &mut fox_out,
            )?;
        }
        for t in &tapped {
            t.source.drain(&mut |m| {
                match m {
                    Incoming::Fixed {
                        kind,
                        vehicle,
                        stamp_ns,
                        seq,
                        origin,
                        bytes,
                    } => {
                        drops.observe(t.index, origin, seq);
                        log_fixed(&t.channel, stamp_ns, bytes, &mut buf);
                        converter.message(kind, vehicle, stamp_ns, bytes, &mut fox_out)?;
                    }
                    Incoming::Swarm {
                        kind,
                        stamp_ns,
                        seq,
                        origin,
                        cdr,
                    } => {
                        drops.observe(t.index, origin, seq);
                        // `swarm/state` and `swarm/beacon` make `/foxglove/swarm`.
                        let body = cdr.get(CDR_HEADER.len()..).unwrap_or_default();
                        converter.message(kind, None, stamp_ns, body, &mut fox_out)?;
                        if t.channel.has_sinks() {
                            t.channel.log_with_meta(
                                cdr,
                                PartialMetadata {
                                    log_time: Some(stamp_ns),
                                },
                            );
                        }
                    }
                    Incoming::Cloud {
                        vehicle,
                        header,
                        points,
                    } => {
                        // Clouds are the bulk: converted only while someone watches.
                        if fox_channels.iter().any(|c| c.has_sinks()) {
                            converter.cloud(
                                vehicle,
                                header.header.stamp_ns,
                                header,
                                points,
                                &mut fox_out,
                            )?;
                        }
                        drops.observe(t.index, 0, header.header.seq);
                        if t.channel.has_sinks() {
                            encode_cloud_cdr(header, points, &mut buf);
                            t.channel.log_with_meta(
                                &buf,
                                PartialMetadata {
                                    log_time: Some(header.header.stamp_ns),
                                },
                            );
                        }
                    }
                }
                Ok(())
            })?;
        }
        if let Some(t) = latest {
            server.broadcast_time(t);
        }
        if drops.dropped() > reported_drops && last_report.elapsed() >= DROP_REPORT {
            let msg = format!(
                "aviary-view: skipped {} of {} messages so far to keep up with the lockstep \
                 (run with --realtime to see every frame)",
                drops.dropped(),
                drops.dropped() + drops.seen()
            );
            eprintln!("{msg}");
            server.publish_status(Status::warning(msg).with_id("aviary-view-drops"));
            reported_drops = drops.dropped();
            last_report = Instant::now();
        }
        if final_frame && !args.keep_serving {
            break;
        }
    }
    if drops.dropped() > 0 {
        eprintln!(
            "aviary-view: skipped {} of {} messages in all",
            drops.dropped(),
            drops.dropped() + drops.seen()
        );
    }
    server.stop().wait_blocking();
    Ok(())
}

/// Logs a fixed-size message on its raw channel as the recorder writes it.
fn log_fixed(channel: &RawChannel, stamp_ns: u64, bytes: &[u8], buf: &mut Vec<u8>) {
    if !channel.has_sinks() {
        return;
    }
    buf.clear();
    buf.extend_from_slice(&CDR_HEADER);
    buf.extend_from_slice(bytes);
    channel.log_with_meta(
        buf,
        PartialMetadata {
            log_time: Some(stamp_ns),
        },
    );
}
