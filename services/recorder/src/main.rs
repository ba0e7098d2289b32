//! The recorder process: subscribes to every topic of the run and writes one MCAP file.
//! A lockstep participant: it acknowledges each clock frame once everything published
//! before it is written, and the sim never runs more than the lag bound ahead.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use aviary_interfaces::bus::{
    exit_on_error, waitset, ProcessContext, Subscriber, WaitOutcome, Waiter,
};
use aviary_interfaces::msgs::{
    event_kind, Ack, CloudHeader, Event, Header, Point, Stamped, RUN_LEVEL,
};
use aviary_interfaces::roles::Role;
use aviary_interfaces::schema::{ros2msg_text, Schema};
use aviary_interfaces::zero_copy::PlainOldDataWithoutPadding;
use aviary_recorder::encoding::cloud_layout_hash;
use aviary_recorder::{
    cloud_schema_text, encode_cdr, encode_cloud_cdr, ChannelSpec, McapRecorder, SequenceTracker,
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
}

struct Sink {
    mcap: McapRecorder,
    seq: SequenceTracker,
    buf: Vec<u8>,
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
        }
        Ok(())
    }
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
    let mut mcap = McapRecorder::create(&output)?;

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

    // Subscribers first (their listeners exist before anyone publishes).
    let clock = open(&ctx, &t.clock(), &mut mcap)?;
    let run_events = open(&ctx, &t.run_events(), &mut mcap)?;
    let stats = open(&ctx, &t.stats(), &mut mcap)?;
    let mut states = Vec::new();
    let mut perceptions = Vec::new();
    let mut references = Vec::new();
    let mut commands = Vec::new();
    let mut events = Vec::new();
    let mut clouds = Vec::new();
    for v in 0..t.vehicles() {
        states.push(open(&ctx, &t.state(v), &mut mcap)?);
        perceptions.push(open(&ctx, &t.perception(v), &mut mcap)?);
        references.push(open(&ctx, &t.reference(v), &mut mcap)?);
        commands.push(open(&ctx, &t.command(v), &mut mcap)?);
        events.push(open(&ctx, &t.vehicle_events(v), &mut mcap)?);
        let ct = t.cloud(v);
        let sub = ctx.bus.cloud_subscriber(&ct)?;
        let channel = mcap.add_channel(&ChannelSpec {
            topic: ct.channel.clone(),
            schema_name: "aviary_msgs/msg/PointCloud".to_string(),
            schema_text: cloud_schema_text(),
            type_name: format!(
                "[{}] + {}",
                Point::schema().type_name,
                CloudHeader::schema().type_name
            ),
            layout_hash: cloud_layout_hash(),
        })?;
        clouds.push((sub, channel, ct.channel.clone()));
    }
    let mut ack = ctx.bus.publisher(&t.recorder_ack())?;
    let mut fault = ctx.bus.publisher(&t.run_events())?;

    let ws = waitset()?;
    let waiter = Waiter::new(&ws, vec![clock.sub.listener()])?;
    ctx.notify_ready()?;

    let mut sink = Sink {
        mcap,
        seq: SequenceTracker::default(),
        buf: Vec::with_capacity(1 << 16),
    };
    let mut last_flush = Instant::now();
    let idle_timeout = Duration::from_secs_f64(ctx.scenario.lockstep.timeout_s.max(1.0) * 6.0);
    let mut finished = false;
    let result: Result<()> = (|| {
        loop {
            // On SIGTERM/SIGINT: one last drain (e.g. the fault event that ended the
            // run), then close the file.
            let mut terminating = false;
            match waiter.wait(idle_timeout)? {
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
                latest = Some(c.header);
                final_frame |= c.is_final();
            }
            sink.drain(&run_events)?;
            sink.drain(&stats)?;
            for v in 0..states.len() {
                sink.drain(&states[v])?;
                let (sub, channel, name) = &clouds[v];
                loop {
                    let mut res = Ok(());
                    let got = sub.receive_with(|h, pts| {
                        res = (|| -> Result<()> {
                            sink.seq.observe(*channel, name, 0, h.header.seq)?;
                            encode_cloud_cdr(h, pts, &mut sink.buf);
                            sink.mcap.write(
                                *channel,
                                h.header.seq,
                                h.header.stamp_ns,
                                &sink.buf,
                            )?;
                            Ok(())
                        })();
                    })?;
                    res?;
                    if !got {
                        break;
                    }
                }
                sink.drain(&perceptions[v])?;
                sink.drain(&references[v])?;
                sink.drain(&commands[v])?;
                sink.drain(&events[v])?;
            }
            if last_flush.elapsed() >= Duration::from_secs(1) {
                sink.mcap.flush()?;
                last_flush = Instant::now();
            }
            if terminating {
                return Ok(());
            }
            if let Some(h) = latest {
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
    let (messages, bytes) = (sink.mcap.messages(), sink.mcap.bytes());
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
