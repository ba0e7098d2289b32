//! The recorder process: subscribes to every topic of the run and writes one MCAP file.
//! A lockstep participant: it acknowledges each clock frame once everything published
//! before it is written, and the sim never runs more than the lag bound ahead.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use aviary_foxglove::FoxgloveConverter;
use aviary_interfaces::bus::{
    exit_on_error, waitset, ProcessContext, SliceData, SliceSubscriber, Subscriber, WaitOutcome,
    Waiter,
};
use aviary_interfaces::msgs::{
    event_kind, Ack, CloudHeader, Event, Header, Point, Stamped, SwarmHeader, RUN_LEVEL,
};
use aviary_interfaces::roles::Role;
use aviary_interfaces::schema::{ros2msg_text, Schema};
use aviary_interfaces::swarm_join::{SliceElement, SliceHeader, SwarmJoin};
use aviary_interfaces::topics::{AnyTopic, Scope, Slice, TopicKind};
use aviary_interfaces::with_message_type;
use aviary_interfaces::zero_copy::PlainOldDataWithoutPadding;
use aviary_recorder::{
    encode_cdr, encode_slice_cdr, slice_schema_text, ChannelSpec, EncodedChannelSpec, McapRecorder,
    RecorderError, SequenceTracker, CDR_HEADER,
};

fn spec<T: Schema>(topic: &str) -> ChannelSpec {
    let s = T::schema();
    ChannelSpec {
        topic: topic.to_string(),
        schema_name: s.ros2_schema_name(),
        schema_text: ros2msg_text(s),
        type_name: s.type_name.to_string(),
        layout_hash: s.layout_hash(),
    }
}

/// One recorded fixed-size topic.
struct Recorded<T: std::fmt::Debug + aviary_interfaces::zero_copy::ZeroCopySend + 'static> {
    sub: Subscriber<T>,
    channel: u16,
    name: String,
    kind: TopicKind,
    vehicle: Option<u32>,
}

/// Longest wall time, and longest sim time, between two closed chunks (but see
/// [`MIN_CHUNK_WALL`]).
const FLUSH_EVERY: Duration = Duration::from_secs(1);
/// Shortest wall time between two closed chunks: each chunk starts a zstd stream, and
/// closing one every simulated second of a run at 45× real time cost 4 % of its
/// real-time factor (measured); so a fast run closes one every 0.1 s of wall time
/// (4.5 s of sim time at 45×), a real-time run every second of both.
const MIN_CHUNK_WALL: Duration = Duration::from_millis(100);

/// The Foxglove channels written beside the raw ones: the converter, the MCAP channel
/// id of each of its outputs and their sequence counters.
struct Foxglove {
    conv: FoxgloveConverter,
    channels: Vec<u16>,
    seq: Vec<u32>,
}

impl Foxglove {
    /// Adds the converter's channels (after every raw channel, so raw channel and
    /// schema ids are the same as without them).
    fn open(conv: FoxgloveConverter, mcap: &mut McapRecorder) -> Result<Self> {
        let channels = conv
            .channels()
            .iter()
            .map(|c| {
                mcap.add_encoded_channel(&EncodedChannelSpec {
                    topic: &c.topic,
                    schema_name: &c.schema_name,
                    schema_encoding: &c.schema_encoding,
                    schema_data: &c.schema_data,
                    message_encoding: &c.message_encoding,
                })
                .with_context(|| format!("adding Foxglove channel {}", c.topic))
            })
            .collect::<Result<Vec<_>>>()?;
        let seq = vec![0; channels.len()];
        Ok(Foxglove {
            conv,
            channels,
            seq,
        })
    }

    /// Converts one raw message (CDR bytes as written) and writes what it yields.
    fn message(
        &mut self,
        mcap: &mut McapRecorder,
        kind: TopicKind,
        vehicle: Option<u32>,
        log_time_ns: u64,
        cdr: &[u8],
    ) -> Result<(), RecorderError> {
        let Foxglove {
            conv,
            channels,
            seq,
        } = self;
        let payload = cdr.get(CDR_HEADER.len()..).unwrap_or_default();
        conv.message(kind, vehicle, log_time_ns, payload, &mut |ch, t, data| {
            write_fox(mcap, channels, seq, ch, t, data)
        })
    }

    /// Writes what the converter still holds for a later message (the swarm frames
    /// whose beacons never came): once, after the last message.
    fn finish(&mut self, mcap: &mut McapRecorder) -> Result<(), RecorderError> {
        let Foxglove {
            conv,
            channels,
            seq,
        } = self;
        conv.finish(&mut |ch, t, data| write_fox(mcap, channels, seq, ch, t, data))
    }

    fn cloud(
        &mut self,
        mcap: &mut McapRecorder,
        vehicle: u32,
        header: &CloudHeader,
        points: &[Point],
    ) -> Result<(), RecorderError> {
        let Foxglove {
            conv,
            channels,
            seq,
        } = self;
        let t = header.header.stamp_ns;
        conv.cloud(vehicle, t, header, points, &mut |ch, t, data| {
            write_fox(mcap, channels, seq, ch, t, data)
        })
    }
}

fn write_fox(
    mcap: &mut McapRecorder,
    channels: &[u16],
    seq: &mut [u32],
    ch: usize,
    t: u64,
    data: &[u8],
) -> Result<(), RecorderError> {
    let (Some(&id), Some(s)) = (channels.get(ch), seq.get_mut(ch)) else {
        return Ok(());
    };
    let n = *s;
    *s = s.wrapping_add(1);
    mcap.write(id, u64::from(n), t, data)
}

struct Sink {
    mcap: McapRecorder,
    seq: SequenceTracker,
    buf: Vec<u8>,
    fox: Option<Foxglove>,
}

impl Sink {
    fn drain<T>(&mut self, r: &Recorded<T>) -> Result<()>
    where
        T: Stamped + PlainOldDataWithoutPadding + std::fmt::Debug + Copy,
    {
        while let Some((msg, origin)) = r.sub.receive_with_origin()? {
            let h = *msg.header();
            self.seq.observe(r.channel, &r.name, origin, h.seq)?;
            encode_cdr(&msg, &mut self.buf);
            self.mcap.write(r.channel, h.seq, h.stamp_ns, &self.buf)?;
            if let Some(fox) = &mut self.fox {
                fox.message(&mut self.mcap, r.kind, r.vehicle, h.stamp_ns, &self.buf)?;
            }
        }
        Ok(())
    }
}

/// One recorded channel, whatever its message type.
trait Drain {
    /// Writes everything received since the last call.
    fn drain(&self, sink: &mut Sink) -> Result<()>;
}

impl<T> Drain for Recorded<T>
where
    T: Stamped + PlainOldDataWithoutPadding + std::fmt::Debug + Copy + 'static,
{
    fn drain(&self, sink: &mut Sink) -> Result<()> {
        sink.drain(self)
    }
}

/// A recorded slice channel (a point cloud, or a swarm topic whose parts are joined
/// into one message per frame, so the file is the same for any grouping).
struct RecordedSlice<E: SliceData, H: SliceData> {
    sub: SliceSubscriber<E, H>,
    channel: u16,
    name: String,
    kind: TopicKind,
    vehicle: Option<u32>,
    /// Swarm topics: the parts of the frames not yet complete.
    join: Option<std::cell::RefCell<SwarmJoin<E>>>,
    /// Joined messages written (their `seq`).
    joined: std::cell::Cell<u64>,
}

impl<E, H> RecordedSlice<E, H>
where
    E: SliceData + SliceElement + PlainOldDataWithoutPadding,
    H: SliceData + SliceHeader + PlainOldDataWithoutPadding + AsSwarm,
{
    fn write(&self, sink: &mut Sink, h: &H, elements: &[E]) -> Result<()> {
        let seq = h.header().seq;
        encode_slice_cdr(h, elements, &mut sink.buf);
        sink.mcap
            .write(self.channel, seq, h.header().stamp_ns, &sink.buf)?;
        if let Some(fox) = &mut sink.fox {
            match (H::as_cloud(h), E::as_points(elements), self.vehicle) {
                (Some(ch), Some(pts), Some(v)) => fox.cloud(&mut sink.mcap, v, ch, pts)?,
                _ => fox.message(
                    &mut sink.mcap,
                    self.kind,
                    None,
                    h.header().stamp_ns,
                    &sink.buf,
                )?,
            }
        }
        Ok(())
    }
}

/// Downcasts of the slice types the Foxglove converter knows.
trait AsSwarm: Sized {
    fn as_cloud(h: &Self) -> Option<&CloudHeader>;
    fn as_swarm(h: &Self) -> Option<&SwarmHeader>;
    fn from_swarm(h: SwarmHeader) -> Option<Self>;
}

impl AsSwarm for CloudHeader {
    fn as_cloud(h: &Self) -> Option<&CloudHeader> {
        Some(h)
    }
    fn as_swarm(_: &Self) -> Option<&SwarmHeader> {
        None
    }
    fn from_swarm(_: SwarmHeader) -> Option<Self> {
        None
    }
}

impl AsSwarm for SwarmHeader {
    fn as_cloud(_: &Self) -> Option<&CloudHeader> {
        None
    }
    fn as_swarm(h: &Self) -> Option<&SwarmHeader> {
        Some(h)
    }
    fn from_swarm(h: SwarmHeader) -> Option<Self> {
        Some(h)
    }
}

impl<E, H> Drain for RecordedSlice<E, H>
where
    E: SliceData + SliceElement + PlainOldDataWithoutPadding,
    H: SliceData + SliceHeader + PlainOldDataWithoutPadding + AsSwarm,
{
    fn drain(&self, sink: &mut Sink) -> Result<()> {
        loop {
            let mut res = Ok(());
            let got = self.sub.receive_with_origin(|origin, h, elements| {
                res = (|| -> Result<()> {
                    sink.seq
                        .observe(self.channel, &self.name, origin, h.header().seq)?;
                    let (Some(join), Some(sh)) = (&self.join, H::as_swarm(h)) else {
                        return self.write(sink, h, elements);
                    };
                    let joined = join
                        .borrow_mut()
                        .push(sh, elements)
                        .with_context(|| format!("joining the parts of `{}`", self.name))?;
                    if let Some((mut whole, all)) = joined {
                        whole.header.seq = self.joined.get();
                        self.joined.set(self.joined.get() + 1);
                        if let Some(wh) = H::from_swarm(whole) {
                            self.write(sink, &wh, &all)?;
                        }
                    }
                    Ok(())
                })();
            })?;
            res?;
            if !got {
                return Ok(());
            }
        }
    }
}

/// Subscribes to `topic` (of any row of the topic table) and adds its channel.
fn open_any(
    ctx: &ProcessContext,
    topic: &AnyTopic,
    mcap: &mut McapRecorder,
) -> Result<Box<dyn Drain>> {
    with_message_type!(topic.kind, T => {
        Ok(Box::new(open(ctx, &topic.typed::<T>(), mcap)?) as Box<dyn Drain>)
    }, slice E, H => {
        let st = topic.typed::<Slice<E, H>>();
        let sub = ctx.bus.slice_subscriber(&st)?;
        let spec = topic.kind.spec();
        let slice = spec.slice.context("a slice row without its slice spec")?;
        let channel = mcap.add_channel(&ChannelSpec {
            topic: st.channel.clone(),
            schema_name: slice.message.to_string(),
            schema_text: slice_schema_text(E::schema(), &slice),
            type_name: format!("[{}] + {}", E::schema().type_name, H::schema().type_name),
            layout_hash: spec.layout_hash(),
        })?;
        let join = (spec.scope == Scope::Swarm).then(|| {
            std::cell::RefCell::new(SwarmJoin::new(
                ctx.topics.vehicles(),
                ctx.scenario.lockstep.max_lag_frames as usize + 16,
            ))
        });
        Ok(Box::new(RecordedSlice::<E, H> {
            sub,
            channel,
            name: st.channel.clone(),
            kind: topic.kind,
            vehicle: st.vehicle,
            join,
            joined: std::cell::Cell::new(0),
        }) as Box<dyn Drain>)
    })
}

/// CPU time (user + system) this process has used so far [s] (`getrusage`; 0 if it
/// fails).
fn process_cpu_s() -> f64 {
    // SAFETY: `getrusage` writes only into the zero-initialised `rusage` it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) } != 0 {
        return 0.0;
    }
    let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    s(usage.ru_utime) + s(usage.ru_stime)
}

fn main() {
    exit_on_error("aviary-recorder", run());
}

fn open<T>(
    ctx: &ProcessContext,
    topic: &aviary_interfaces::topics::Topic<T>,
    mcap: &mut McapRecorder,
) -> Result<Recorded<T>>
where
    T: Schema + std::fmt::Debug + aviary_interfaces::zero_copy::ZeroCopySend + Copy + 'static,
{
    let sub = ctx.bus.subscriber(topic)?;
    let channel = mcap.add_channel(&spec::<T>(&topic.channel))?;
    Ok(Recorded {
        sub,
        channel,
        name: topic.channel.clone(),
        kind: topic.kind,
        vehicle: topic.vehicle,
    })
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Recorder).context("recorder start-up")?;
    let output: PathBuf = ctx
        .args
        .output
        .clone()
        .context("the recorder needs --output PATH")?;
    let t = &ctx.topics;
    let foxglove = !ctx.args.no_foxglove;
    // The `ros2` profile requires every channel to be ros2msg/cdr: only without the
    // Foxglove (protobuf) channels does the file claim it.
    let mut mcap = if foxglove {
        McapRecorder::create_with_profile(&output, "")?
    } else {
        McapRecorder::create(&output)?
    };

    let mut meta = BTreeMap::new();
    meta.insert("run".to_string(), ctx.args.run.to_string());
    meta.insert("scenario_name".to_string(), ctx.scenario.name.clone());
    meta.insert("seed".to_string(), ctx.scenario.seed.to_string());
    meta.insert(
        "scenario_toml".to_string(),
        std::fs::read_to_string(&ctx.args.scenario_path).unwrap_or_default(),
    );
    meta.insert(
        "aviary_version".to_string(),
        env!("CARGO_PKG_VERSION").to_string(),
    );
    mcap.metadata("aviary.run", meta)?;

    // Subscribers first (their listeners exist before anyone publishes): every
    // recorded row of the topic table, run-level ones then each vehicle's.
    let clock = open(&ctx, &t.clock(), &mut mcap)?;
    let mut run_level: Vec<Box<dyn Drain>> = Vec::new();
    let mut per_vehicle: Vec<Vec<Box<dyn Drain>>> = (0..t.vehicles()).map(|_| Vec::new()).collect();
    for topic in t.all() {
        let spec = topic.kind.spec();
        if !spec.recorded || topic.kind == TopicKind::Clock {
            continue;
        }
        let drain = open_any(&ctx, &topic, &mut mcap)?;
        match topic.vehicle {
            Some(v) => per_vehicle[v as usize].push(drain),
            None => run_level.push(drain),
        }
    }
    let fox = if foxglove {
        Some(Foxglove::open(
            FoxgloveConverter::new(&ctx.scenario),
            &mut mcap,
        )?)
    } else {
        None
    };
    let mut ack = ctx.bus.publisher(&t.recorder_ack())?;
    let mut fault = ctx.bus.publisher(&t.run_events())?;

    let ws = waitset()?;
    let waiter = Waiter::new(&ws, vec![clock.sub.listener()])?;
    ctx.notify_ready()?;

    let mut sink = Sink {
        mcap,
        seq: SequenceTracker::default(),
        buf: Vec::with_capacity(1 << 16),
        fox,
    };
    // A chunk is closed every FLUSH_EVERY of wall time and of sim time (no more often
    // than MIN_CHUNK_WALL), so a killed recorder loses at most that much (readers stop at the torn last chunk,
    // `aviary recover` rewrites the rest complete).
    let mut last_flush = Instant::now();
    let mut last_flush_stamp = 0u64;
    // Time blocked in the wait, and the clock frames drained: the rest of the loop's
    // wall time is the recorder's busy time (draining, encoding, compressing,
    // writing), reported in the `aviary.recorder` metadata record.
    let loop_start = Instant::now();
    let mut waited = Duration::ZERO;
    let mut clock_frames = 0u64;
    let idle_timeout = Duration::from_secs_f64(ctx.scenario.lockstep.timeout_s.max(1.0) * 6.0);
    let mut finished = false;
    let result: Result<()> = (|| {
        loop {
            // On SIGTERM/SIGINT: one last drain (e.g. the fault event that ended the
            // run), then close the file.
            let mut terminating = false;
            let wait_start = Instant::now();
            let outcome = waiter.wait(idle_timeout);
            waited += wait_start.elapsed();
            match outcome? {
                WaitOutcome::Terminate => terminating = true,
                WaitOutcome::TimedOut => {
                    bail!(
                        "no clock for {:.0} s: is the sim alive?",
                        idle_timeout.as_secs_f64()
                    )
                }
                WaitOutcome::Notified => {}
            }
            // Clock first: everything published before the latest clock is then in
            // the other subscribers' buffers.
            let mut latest = None;
            let mut final_frame = false;
            while let Some((c, origin)) = clock.sub.receive_with_origin()? {
                sink.seq
                    .observe(clock.channel, &clock.name, origin, c.header.seq)?;
                encode_cdr(&c, &mut sink.buf);
                sink.mcap
                    .write(clock.channel, c.header.seq, c.header.stamp_ns, &sink.buf)?;
                if let Some(fox) = &mut sink.fox {
                    fox.message(
                        &mut sink.mcap,
                        TopicKind::Clock,
                        None,
                        c.header.stamp_ns,
                        &sink.buf,
                    )?;
                }
                latest = Some(c.header);
                final_frame |= c.is_final();
            }
            for d in &run_level {
                d.drain(&mut sink)?;
            }
            for channels in &per_vehicle {
                for d in channels {
                    d.drain(&mut sink)?;
                }
            }
            let stamp = latest.map_or(last_flush_stamp, |h| h.stamp_ns);
            let since = last_flush.elapsed();
            if since >= FLUSH_EVERY
                || (since >= MIN_CHUNK_WALL
                    && stamp.saturating_sub(last_flush_stamp) >= FLUSH_EVERY.as_nanos() as u64)
            {
                sink.mcap.flush()?;
                last_flush = Instant::now();
                last_flush_stamp = stamp;
            }
            if terminating {
                return Ok(());
            }
            if let Some(h) = latest {
                clock_frames = h.frame + 1;
                if final_frame {
                    finished = true;
                    return Ok(());
                }
                ack.publish(Ack {
                    header: Header::new(RUN_LEVEL, h.frame, h.stamp_ns, 0),
                    messages: sink.mcap.messages(),
                    bytes: sink.mcap.bytes(),
                })?;
            }
        }
    })();
    if let Err(e) = &result {
        let _ = fault.publish(Event::new(
            Header::new(RUN_LEVEL, 0, 0, 0),
            event_kind::FAULT,
            0,
            0.0,
            "recorder",
            &format!("{e:#}"),
        ));
    }
    if let Some(fox) = &mut sink.fox {
        fox.finish(&mut sink.mcap)
            .context("writing the last Foxglove frames")?;
    }
    let (messages, bytes) = (sink.mcap.messages(), sink.mcap.bytes());
    let busy = loop_start.elapsed().saturating_sub(waited);
    let own = BTreeMap::from([
        ("busy_s".to_string(), format!("{:.6}", busy.as_secs_f64())),
        ("cpu_s".to_string(), format!("{:.6}", process_cpu_s())),
        ("clock_frames".to_string(), clock_frames.to_string()),
        ("messages".to_string(), messages.to_string()),
        ("bytes".to_string(), bytes.to_string()),
    ]);
    sink.mcap.metadata("aviary.recorder", own)?;
    sink.mcap.finish().context("finishing the MCAP file")?;
    if finished {
        // The file is complete: let the sim end the run.
        ack.publish(Ack {
            header: Header::new(RUN_LEVEL, u64::MAX, 0, 0),
            messages,
            bytes,
        })?;
    }
    result?;
    eprintln!(
        "aviary-recorder: wrote {messages} messages ({:.1} MB) to {}",
        bytes as f64 / 1e6,
        output.display()
    );
    Ok(())
}
