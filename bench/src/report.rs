//! Results of both commands: rows, the ratios the issue asks for, the printed tables
//! and the JSON written by `--json FILE`.

use std::fmt::Write as _;

use serde::Serialize;

use crate::stats::{ratio, Summary};
use crate::Transport;

/// One transport × payload result of `bus-hop`.
#[derive(Debug, Clone, Serialize)]
pub struct HopRow {
    /// Payload label (`Clock (56 B)`, `cloud 1 MiB (87381 pts)`).
    pub payload: String,
    /// Bytes of one message as the bus carries it (payload + user header) [B].
    pub payload_bytes: usize,
    pub transport: Transport,
    /// One-way hop latency = ping-pong round trip / 2, over the measured round trips.
    pub one_way: Summary,
    /// Messages of the timed streaming run (window-bounded, see `HopReport::window`).
    pub stream_messages: u64,
    /// Wall time of the timed streaming run [s].
    pub stream_s: f64,
    /// Streaming throughput [messages/s].
    pub msgs_per_s: f64,
    /// Streaming throughput [MB/s] (10^6 B/s of `payload_bytes`).
    pub mb_per_s: f64,
}

impl HopRow {
    /// Builds a row from the measured one-way latencies and one streaming run.
    pub fn new(
        payload: String,
        payload_bytes: usize,
        transport: Transport,
        one_way: Summary,
        stream_messages: u64,
        stream_s: f64,
    ) -> HopRow {
        let msgs_per_s = if stream_s > 0.0 {
            stream_messages as f64 / stream_s
        } else {
            0.0
        };
        HopRow {
            payload,
            payload_bytes,
            transport,
            one_way,
            stream_messages,
            stream_s,
            msgs_per_s,
            mb_per_s: msgs_per_s * payload_bytes as f64 / 1e6,
        }
    }
}

/// A cost ratio between two transports at one payload: latency `a / b`, throughput
/// `b / a` (so above 1 always means `a` is slower).
#[derive(Debug, Clone, Serialize)]
pub struct Ratio {
    /// `aviary / bare` or `socket / aviary`.
    pub what: String,
    pub payload: String,
    pub p50: Option<f64>,
    pub p99: Option<f64>,
    pub mean: Option<f64>,
    pub throughput: Option<f64>,
    /// The goal, in words (`≤ 1.5`, `≥ 10`).
    pub goal: String,
    /// Whether the p50 ratio meets the goal.
    pub p50_meets_goal: Option<bool>,
}

fn cost_ratio(what: &str, a: &HopRow, b: &HopRow, goal: &str, meets: fn(f64) -> bool) -> Ratio {
    let p50 = ratio(a.one_way.p50_ns as f64, b.one_way.p50_ns as f64);
    Ratio {
        what: what.to_string(),
        payload: a.payload.clone(),
        p50,
        p99: ratio(a.one_way.p99_ns as f64, b.one_way.p99_ns as f64),
        mean: ratio(a.one_way.mean_ns, b.one_way.mean_ns),
        throughput: ratio(b.msgs_per_s, a.msgs_per_s),
        goal: goal.to_string(),
        p50_meets_goal: p50.map(meets),
    }
}

/// The ratios of the issue: Aviary / bare iceoryx2 at every payload (goal ≤ 1.5) and
/// socket / Aviary at the largest payload (goal ≥ 10).
pub fn hop_ratios(rows: &[HopRow]) -> Vec<Ratio> {
    let find = |payload: &str, t: Transport| {
        rows.iter()
            .find(|r| r.payload == payload && r.transport == t)
    };
    let mut payloads: Vec<(&str, usize)> = Vec::new();
    for r in rows {
        if !payloads.iter().any(|(p, _)| *p == r.payload) {
            payloads.push((&r.payload, r.payload_bytes));
        }
    }
    let mut out = Vec::new();
    for (p, _) in &payloads {
        if let (Some(a), Some(b)) = (find(p, Transport::Aviary), find(p, Transport::Bare)) {
            out.push(cost_ratio("aviary / bare", a, b, "≤ 1.5", |x| x <= 1.5));
        }
    }
    if let Some((p, _)) = payloads.iter().max_by_key(|(_, bytes)| *bytes) {
        if let (Some(s), Some(a)) = (find(p, Transport::Socket), find(p, Transport::Aviary)) {
            out.push(cost_ratio("socket / aviary", s, a, "≥ 10", |x| x >= 10.0));
        }
    }
    out
}

/// Everything `bus-hop` measured (`--json FILE` writes this).
#[derive(Debug, Clone, Serialize)]
pub struct HopReport {
    /// The command line that produced it.
    pub command: String,
    pub quick: bool,
    /// Timed round trips (and streamed messages) per transport × payload.
    pub round_trips: usize,
    /// Untimed round trips (and streamed messages) per transport × payload first.
    pub warmup: usize,
    /// Round trips per turn: the transports of a payload take turns of this many.
    pub turn: usize,
    /// Streamed messages per turn.
    pub stream_turn: usize,
    /// Most messages in flight in the streaming run.
    pub window: usize,
    /// The CPU every process was pinned to; `None` with `--no-pin`.
    pub pinned_cpu: Option<usize>,
    /// `/proc/loadavg` before and after.
    pub load_before: String,
    pub load_after: String,
    pub rows: Vec<HopRow>,
    pub ratios: Vec<Ratio>,
}

/// The placement line of a table.
fn placement(cpu: Option<usize>) -> String {
    match cpu {
        Some(c) => format!("all processes pinned to CPU {c} (--no-pin: scheduler's placement)"),
        None => "processes placed by the scheduler (--no-pin)".to_string(),
    }
}

fn us(ns: f64) -> f64 {
    ns / 1e3
}

fn opt(x: Option<f64>) -> String {
    x.map_or_else(|| "-".to_string(), |v| format!("{v:.2}"))
}

impl HopReport {
    /// The printed table and ratios.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "bus hop: one-way latency = ping-pong round trip / 2 ({} timed round trips after {} \
             warm-up, transports interleaved in turns of {}); throughput = streaming, window {} \
             (turns of {})",
            self.round_trips, self.warmup, self.turn, self.window, self.stream_turn
        );
        let _ = writeln!(
            s,
            "{:<26} {:<15} {:>9} {:>9} {:>9} {:>11} {:>9}",
            "payload", "transport", "p50 [µs]", "p99 [µs]", "mean [µs]", "msg/s", "MB/s"
        );
        let mut last = "";
        for r in &self.rows {
            let label = if r.payload == last { "" } else { &r.payload };
            last = &r.payload;
            let _ = writeln!(
                s,
                "{:<26} {:<15} {:>9.2} {:>9.2} {:>9.2} {:>11.0} {:>9.1}",
                label,
                r.transport.label(),
                us(r.one_way.p50_ns as f64),
                us(r.one_way.p99_ns as f64),
                us(r.one_way.mean_ns),
                r.msgs_per_s,
                r.mb_per_s
            );
        }
        let _ = writeln!(
            s,
            "\nratios (latency a/b, throughput b/a; above 1 = a slower):"
        );
        let _ = writeln!(
            s,
            "{:<16} {:<26} {:>6} {:>6} {:>6} {:>10}  goal (p50)",
            "a / b", "payload", "p50", "p99", "mean", "throughput"
        );
        for q in &self.ratios {
            let verdict = match q.p50_meets_goal {
                Some(true) => "met",
                Some(false) => "NOT met",
                None => "-",
            };
            let _ = writeln!(
                s,
                "{:<16} {:<26} {:>6} {:>6} {:>6} {:>10}  {} {}",
                q.what,
                q.payload,
                opt(q.p50),
                opt(q.p99),
                opt(q.mean),
                opt(q.throughput),
                q.goal,
                verdict
            );
        }
        let _ = writeln!(
            s,
            "{}; load average before: {}  after: {}",
            placement(self.pinned_cpu),
            self.load_before,
            self.load_after
        );
        s
    }
}

/// Everything `lockstep` measured (`--json FILE` writes this).
#[derive(Debug, Clone, Serialize)]
pub struct LockstepReport {
    pub command: String,
    pub quick: bool,
    /// Timed frames of each variant (over all rounds).
    pub frames: usize,
    /// Untimed frames of each variant before the first round.
    pub warmup: usize,
    /// Rounds: the chain and the ring alternate in blocks of `frames / rounds`.
    pub rounds: usize,
    /// The CPU every process was pinned to; `None` with `--no-pin`.
    pub pinned_cpu: Option<usize>,
    pub load_before: String,
    pub load_after: String,
    /// Per-frame time of the Aviary chain sim → sensing → planning → control → sim.
    pub chain: Summary,
    /// Per-frame time of the bare ring: 4 iceoryx2 event wake-ups, no payload.
    pub ring: Summary,
    pub ratio_p50: Option<f64>,
    pub ratio_p99: Option<f64>,
    pub ratio_mean: Option<f64>,
    /// The goal for the ratio (`≤ 2`).
    pub goal: String,
    pub p50_meets_goal: Option<bool>,
}

impl LockstepReport {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        command: String,
        quick: bool,
        frames: usize,
        warmup: usize,
        rounds: usize,
        load: (String, String),
        chain: Summary,
        ring: Summary,
    ) -> LockstepReport {
        let ratio_p50 = ratio(chain.p50_ns as f64, ring.p50_ns as f64);
        LockstepReport {
            command,
            quick,
            frames,
            warmup,
            rounds,
            pinned_cpu: None,
            load_before: load.0,
            load_after: load.1,
            chain,
            ring,
            ratio_p50,
            ratio_p99: ratio(chain.p99_ns as f64, ring.p99_ns as f64),
            ratio_mean: ratio(chain.mean_ns, ring.mean_ns),
            goal: "≤ 2".to_string(),
            p50_meets_goal: ratio_p50.map(|r| r <= 2.0),
        }
    }

    /// The printed table and ratio.
    pub fn table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "lockstep: per-frame time, sim publish → command back ({} timed frames per variant \
             in {} alternating blocks, {} warm-up)",
            self.frames, self.rounds, self.warmup
        );
        let _ = writeln!(
            s,
            "{:<52} {:>9} {:>9} {:>9} {:>9}",
            "variant", "p50 [µs]", "p99 [µs]", "mean [µs]", "max [µs]"
        );
        for (name, m) in [
            ("aviary chain sim→sensing→planning→control→sim", &self.chain),
            (
                "bare ring: 4 iceoryx2 event wake-ups, no payload",
                &self.ring,
            ),
        ] {
            let _ = writeln!(
                s,
                "{:<52} {:>9.2} {:>9.2} {:>9.2} {:>9.1}",
                name,
                us(m.p50_ns as f64),
                us(m.p99_ns as f64),
                us(m.mean_ns),
                us(m.max_ns as f64)
            );
        }
        let verdict = match self.p50_meets_goal {
            Some(true) => "met",
            Some(false) => "NOT met",
            None => "-",
        };
        let _ = writeln!(
            s,
            "ratio chain / ring: p50 {}  p99 {}  mean {}  (goal p50 {} {})",
            opt(self.ratio_p50),
            opt(self.ratio_p99),
            opt(self.ratio_mean),
            self.goal,
            verdict
        );
        let _ = writeln!(
            s,
            "{}; load average before: {}  after: {}",
            placement(self.pinned_cpu),
            self.load_before,
            self.load_after
        );
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(p50: u64) -> Summary {
        Summary {
            n: 10,
            p50_ns: p50,
            p99_ns: 2 * p50,
            mean_ns: p50 as f64,
            min_ns: p50 / 2,
            max_ns: 3 * p50,
        }
    }

    fn row(payload: &str, bytes: usize, t: Transport, p50: u64, rate: f64) -> HopRow {
        HopRow::new(payload.into(), bytes, t, summary(p50), rate as u64, 1.0)
    }

    #[test]
    fn throughput_from_stream() {
        let r = HopRow::new("x".into(), 1_000_000, Transport::Bare, summary(1), 500, 2.0);
        assert_eq!(r.msgs_per_s, 250.0);
        assert_eq!(r.mb_per_s, 250.0);
        let zero = HopRow::new("x".into(), 1, Transport::Bare, summary(1), 0, 0.0);
        assert_eq!(zero.msgs_per_s, 0.0);
    }

    #[test]
    fn ratios_per_payload_and_socket_at_largest() {
        let rows = vec![
            row("small", 56, Transport::Aviary, 6, 100.0),
            row("small", 56, Transport::Bare, 4, 200.0),
            row("small", 56, Transport::Socket, 20, 50.0),
            row("big", 1 << 20, Transport::Aviary, 100, 10.0),
            row("big", 1 << 20, Transport::Bare, 90, 10.0),
            row("big", 1 << 20, Transport::Socket, 2000, 1.0),
        ];
        let q = hop_ratios(&rows);
        assert_eq!(q.len(), 3);
        assert_eq!(
            (q[0].what.as_str(), q[0].payload.as_str()),
            ("aviary / bare", "small")
        );
        assert_eq!(q[0].p50, Some(1.5));
        assert_eq!(q[0].throughput, Some(2.0));
        assert_eq!(q[0].p50_meets_goal, Some(true));
        assert_eq!(q[2].what, "socket / aviary");
        assert_eq!(q[2].payload, "big");
        assert_eq!(q[2].p50, Some(20.0));
        assert_eq!(q[2].throughput, Some(10.0));
        assert_eq!(q[2].p50_meets_goal, Some(true));
    }

    #[test]
    fn tables_mention_every_row() {
        let rows = vec![
            row("small", 56, Transport::Aviary, 6000, 100.0),
            row("small", 56, Transport::Bare, 4000, 200.0),
        ];
        let ratios = hop_ratios(&rows);
        let rep = HopReport {
            command: "aviary-bench bus-hop".into(),
            quick: true,
            round_trips: 10,
            warmup: 1,
            turn: 5,
            stream_turn: 10,
            window: 4,
            pinned_cpu: Some(1),
            load_before: "0".into(),
            load_after: "0".into(),
            rows,
            ratios,
        };
        let t = rep.table();
        assert!(t.contains("aviary bus") && t.contains("bare iceoryx2"));
        assert!(t.contains("6.00") && t.contains("1.50"));
        assert!(t.contains("pinned to CPU 1"));
        let l = LockstepReport::new(
            "x".into(),
            true,
            10,
            1,
            1,
            ("0".into(), "0".into()),
            summary(30_000),
            summary(10_000),
        );
        assert_eq!(l.ratio_p50, Some(3.0));
        assert_eq!(l.p50_meets_goal, Some(false));
        assert!(l.table().contains("NOT met"));
    }
}
