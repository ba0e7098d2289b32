//! `aviary topic list|echo|hz`: inspect the topics of live runs (of `aviary run` and of
//! `aviary replay` alike) without any opt-in from the run. Types come from the
//! services themselves and are decoded with the message schemas.

use std::io::Write;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use aviary_interfaces::bus::{list_topics, waitset, Bus, RawSubscriber, WaitOutcome, Waiter};
use aviary_interfaces::decode::to_json;
use aviary_interfaces::msgs::{all_schemas, Header, Point};
use aviary_interfaces::schema::{MessageSchema, Schema};
use aviary_interfaces::topics::RunName;
use aviary_interfaces::zero_copy::from_bytes;
use clap::Subcommand;

use crate::manifest::RunManifest;

#[derive(Debug, Subcommand)]
pub enum TopicCmd {
    /// Every topic with its type and publisher/subscriber counts (all live runs
    /// without --run).
    List {
        #[arg(long)]
        run: Option<String>,
    },
    /// Print messages decoded field by field.
    Echo {
        /// Topic, relative (`v0/state`) or full (`aviary/<run>/v0/state`).
        topic: String,
        #[arg(long)]
        run: Option<String>,
        /// Stop after N messages.
        #[arg(short = 'n', long = "count")]
        count: Option<u64>,
        /// One JSON object per line.
        #[arg(long)]
        json: bool,
    },
    /// Measure a topic's rate (wall clock and sim time), bandwidth and losses.
    Hz {
        topic: String,
        #[arg(long)]
        run: Option<String>,
        /// Report window [s], above 0 and at most 3600.
        #[arg(long, default_value_t = 1.0)]
        window: f64,
        /// Stop after N reports.
        #[arg(short = 'n', long = "count")]
        count: Option<u64>,
    },
}

/// Runs a `topic` subcommand.
pub fn topic(cmd: &TopicCmd) -> Result<()> {
    match cmd {
        TopicCmd::List { run } => list(run.as_deref()),
        TopicCmd::Echo {
            topic,
            run,
            count,
            json,
        } => echo(topic, run.as_deref(), *count, *json),
        TopicCmd::Hz {
            topic,
            run,
            window,
            count,
        } => {
            if !(*window > 0.0 && *window <= MAX_WINDOW_S) {
                bail!("--window must be above 0 and at most {MAX_WINDOW_S} s, got {window:?}");
            }
            hz(topic, run.as_deref(), *window, *count)
        }
    }
}

/// A live run: the named one, or the only one, or an error listing them.
fn live_run(run: Option<&str>, topic: &str) -> Result<RunName> {
    let live = RunManifest::live_runs();
    let names = || {
        live.iter()
            .map(|(r, _)| r.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    // A full topic name carries its run.
    let from_topic = topic
        .strip_prefix("aviary/")
        .and_then(|rest| rest.split_once('/'))
        .map(|(r, _)| r);
    let wanted = run.or(from_topic);
    match wanted {
        Some(name) => {
            let run = RunName::new(name)?;
            if !live.iter().any(|(r, _)| *r == run) {
                bail!(
                    "no live run `{run}` (live runs: {})",
                    if live.is_empty() {
                        "none".to_string()
                    } else {
                        names()
                    }
                );
            }
            Ok(run)
        }
        None => match live.as_slice() {
            [(r, _)] => Ok(r.clone()),
            [] => bail!("no live run (start one with `aviary run --realtime` or `aviary replay`)"),
            _ => bail!("several live runs ({}): choose one with --run", names()),
        },
    }
}

/// Full service name of `topic` in `run`.
fn full_name(run: &RunName, topic: &str) -> String {
    if topic.starts_with("aviary/") {
        topic.to_string()
    } else {
        format!("aviary/{run}/{}", topic.trim_start_matches('/'))
    }
}

fn tool_bus(run: &RunName, what: &str) -> Result<Bus> {
    Bus::open(run, &format!("tool-{what}-{}", std::process::id()))
        .with_context(|| format!("attaching to run `{run}`"))
}

fn list(run: Option<&str>) -> Result<()> {
    let runs: Vec<(RunName, RunManifest)> = match run {
        Some(name) => {
            let run = live_run(Some(name), "")?;
            let m = RunManifest::read(&run).context("reading the run manifest")?;
            vec![(run, m)]
        }
        None => RunManifest::live_runs(),
    };
    if runs.is_empty() {
        println!("no live run");
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    for (run, m) in runs {
        writeln!(
            out,
            "run `{run}` ({}, scenario `{}`, pid {})",
            m.kind, m.scenario, m.pid
        )?;
        let bus = tool_bus(&run, "list")?;
        let topics = list_topics(&bus)?;
        let prefix = format!("aviary/{run}/");
        let rows: Vec<[String; 3]> = topics
            .iter()
            .map(|t| {
                let ty = if t.slice {
                    format!("[{}] + {}", t.type_name, t.user_header)
                } else {
                    t.type_name.clone()
                };
                [
                    t.name.strip_prefix(&prefix).unwrap_or(&t.name).to_string(),
                    ty,
                    format!(
                        "{}/{} pub, {}/{} sub",
                        t.publishers, t.max_publishers, t.subscribers, t.max_subscribers
                    ),
                ]
            })
            .collect();
        let w0 = rows.iter().map(|r| r[0].len()).max().unwrap_or(5).max(5);
        let w1 = rows.iter().map(|r| r[1].len()).max().unwrap_or(4).max(4);
        writeln!(out, "  {:w0$}  {:w1$}  PORTS", "TOPIC", "TYPE")?;
        for r in rows {
            writeln!(out, "  {:w0$}  {:w1$}  {}", r[0], r[1], r[2])?;
        }
    }
    Ok(())
}

fn schema_of(type_name: &str) -> Option<&'static MessageSchema> {
    all_schemas().into_iter().find(|s| s.type_name == type_name)
}

/// Decodes one sample of `sub` into JSON.
fn sample_json(sub: &RawSubscriber, header: &[u8], payload: &[u8]) -> Result<serde_json::Value> {
    if sub.slice {
        // A cloud (`[Point]` + `CloudHeader`) or a swarm part (`[AgentState]`, … +
        // `SwarmHeader`): the header, the element count and the first elements.
        let (element, user_header) =
            match (schema_of(&sub.type_name), schema_of(&sub.header_type_name)) {
                (Some(e), Some(h)) => (e, h),
                _ => bail!(
                    "cannot decode slices of `{}` under `{}`",
                    sub.type_name,
                    sub.header_type_name
                ),
            };
        let mut v = to_json(user_header, header)?;
        let n = payload.len() / sub.element_size.max(1);
        let first: Vec<serde_json::Value> = payload
            .chunks_exact(sub.element_size.max(1))
            .take(3)
            .map(|p| to_json(element, p))
            .collect::<Result<_, _>>()?;
        let field = if element.type_name == Point::schema().type_name {
            "points"
        } else {
            "elements"
        };
        v[field] = serde_json::Value::from(n);
        v[format!("first_{field}")] = serde_json::Value::Array(first);
        Ok(v)
    } else {
        let schema = schema_of(&sub.type_name)
            .with_context(|| format!("no schema for type `{}` in this build", sub.type_name))?;
        Ok(to_json(schema, payload)?)
    }
}

/// Blocks on `sub`'s listener and calls `on_sample` for every sample until it returns
/// false, or the run ends. `on_tick` runs at least every `tick`.
fn follow(
    run: &RunName,
    sub: &RawSubscriber,
    tick: Duration,
    mut on_sample: impl FnMut(&[u8], &[u8]) -> Result<bool>,
    mut on_tick: impl FnMut() -> Result<bool>,
) -> Result<()> {
    let ws = waitset()?;
    let waiter = Waiter::new(&ws, vec![sub.listener()])?;
    loop {
        let mut go_on = true;
        let mut failure = None;
        while go_on {
            let got = sub.receive_with(|h, p| match on_sample(h, p) {
                Ok(more) => go_on = more,
                Err(e) => {
                    failure = Some(e);
                    go_on = false;
                }
            })?;
            if !got {
                break;
            }
        }
        if let Some(e) = failure {
            return Err(e);
        }
        if !go_on || !on_tick()? {
            return Ok(());
        }
        match waiter.wait(tick)? {
            WaitOutcome::Terminate => return Ok(()),
            WaitOutcome::TimedOut => {
                if !RunManifest::read(run).is_some_and(|m| m.alive()) {
                    eprintln!("aviary: run `{run}` ended");
                    return Ok(());
                }
            }
            WaitOutcome::Notified => {}
        }
    }
}

fn echo(topic: &str, run: Option<&str>, count: Option<u64>, json: bool) -> Result<()> {
    let run = live_run(run, topic)?;
    let name = full_name(&run, topic);
    let bus = tool_bus(&run, "echo")?;
    let sub = RawSubscriber::open(&bus, &name)?;
    let mut seen = 0u64;
    let mut out = std::io::stdout().lock();
    follow(
        &run,
        &sub,
        Duration::from_millis(500),
        |h, p| {
            let v = sample_json(&sub, h, p)?;
            if json {
                writeln!(out, "{v}")?;
            } else {
                writeln!(out, "---")?;
                print_fields(&mut out, &v, "")?;
            }
            seen += 1;
            Ok(count.is_none_or(|n| seen < n))
        },
        || Ok(true),
    )
}

fn print_fields(out: &mut impl Write, v: &serde_json::Value, path: &str) -> Result<()> {
    match v {
        serde_json::Value::Object(map) => {
            for (k, x) in map {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                print_fields(out, x, &p)?;
            }
        }
        serde_json::Value::Array(items)
            if items.iter().all(|i| i.is_number()) && !items.is_empty() =>
        {
            writeln!(out, "{path}: {v}")?;
        }
        serde_json::Value::Array(items) => {
            for (i, x) in items.iter().enumerate() {
                print_fields(out, x, &format!("{path}[{i}]"))?;
            }
        }
        other => writeln!(out, "{path}: {other}")?,
    }
    Ok(())
}

/// Longest `topic hz --window` [s]: a report at least every hour.
pub const MAX_WINDOW_S: f64 = 3600.0;

/// Rate statistics of one window.
#[derive(Debug, Default)]
struct Window {
    messages: u64,
    bytes: u64,
    elements: u64,
    /// Sim stamps of the first and last message.
    first_stamp: Option<u64>,
    last_stamp: u64,
    /// Sequence gaps (lost messages) per publisher stream.
    lost: u64,
}

fn hz(topic: &str, run: Option<&str>, window: f64, count: Option<u64>) -> Result<()> {
    let run = live_run(run, topic)?;
    let name = full_name(&run, topic);
    let bus = tool_bus(&run, "hz")?;
    let sub = RawSubscriber::open(&bus, &name)?;
    let header_len = std::mem::size_of::<Header>();
    let mut w = Window::default();
    let mut last_seq: Option<u64> = None;
    let mut reports = 0u64;
    let mut t0 = Instant::now();
    let span = Duration::from_secs_f64(window);
    let short = name
        .strip_prefix(&format!("aviary/{run}/"))
        .unwrap_or(&name)
        .to_string();
    let stdout = std::cell::RefCell::new(std::io::stdout().lock());
    let w = std::cell::RefCell::new(&mut w);
    follow(
        &run,
        &sub,
        span / 4,
        |h, p| {
            // Clouds carry the header in the user header, messages in the payload;
            // only the header is read (clouds are counted, not copied).
            let hb = if sub.slice { h } else { p };
            let header = hb.get(..header_len).and_then(from_bytes::<Header>);
            let mut w = w.borrow_mut();
            w.messages += 1;
            w.bytes += (p.len() + h.len()) as u64;
            w.elements += (p.len() / sub.element_size.max(1)) as u64;
            if let Some(hd) = header {
                w.first_stamp.get_or_insert(hd.stamp_ns);
                w.last_stamp = hd.stamp_ns;
                if let Some(prev) = last_seq {
                    if hd.seq > prev + 1 {
                        w.lost += hd.seq - prev - 1;
                    }
                }
                last_seq = Some(hd.seq);
            }
            Ok(true)
        },
        || {
            let elapsed = t0.elapsed();
            if elapsed < span {
                return Ok(true);
            }
            let mut w = w.borrow_mut();
            let secs = elapsed.as_secs_f64();
            let sim_rate = match w.first_stamp {
                Some(first) if w.last_stamp > first && w.messages > 1 => format!(
                    "{:.1} Hz sim",
                    (w.messages - 1) as f64 / ((w.last_stamp - first) as f64 * 1e-9)
                ),
                _ => "– Hz sim".to_string(),
            };
            let per_msg = if sub.slice && w.messages > 0 {
                format!(", {:.0} points/msg", w.elements as f64 / w.messages as f64)
            } else {
                String::new()
            };
            writeln!(
                stdout.borrow_mut(),
                "{short}: {:.1} Hz wall, {sim_rate}, {:.2} MB/s{per_msg}, {} msgs, {} lost",
                w.messages as f64 / secs,
                w.bytes as f64 / secs / 1e6,
                w.messages,
                w.lost
            )?;
            **w = Window::default();
            t0 = Instant::now();
            reports += 1;
            Ok(count.is_none_or(|n| reports < n))
        },
    )
}
