//! Matching the node's outputs with the recorded ones by (vehicle, topic, frame) and
//! diffing each pair leaf field by leaf field ([`diff_fields`]; `header.seq`, which
//! the bus fills, is ignored). An output on one side only is missing or extra — except
//! outputs produced after the vehicle's last recorded output of the topic every step
//! publishes (the wiring's primary): the recording ended first, they are counted apart
//! and not compared.

use std::collections::{BTreeMap, BTreeSet};

use super::field_diff::diff_fields;
use super::inputs::OutputTopic;
use super::recorded::{Output, OutputKey, Recorded};
use super::report::{Divergence, DivergenceKind, TopicStats};
use super::wiring::Wiring;

/// Leaf fields never compared: the bus fills them.
const IGNORED_FIELDS: [&str; 1] = ["header.seq"];

/// The outcome of [`compare`] (the counting part of a `ResimReport`).
#[derive(Debug)]
pub(super) struct Comparison {
    /// Distinct (vehicle, frame) pairs with at least one output compared or unmatched.
    pub frames_compared: u64,
    /// Per (vehicle, topic).
    pub topics: BTreeMap<(u32, OutputTopic), TopicStats>,
    /// Divergent outputs in all (field differences, missing and extra).
    pub divergent_outputs: u64,
    /// The first divergence of each vehicle.
    pub first_per_vehicle: BTreeMap<u32, Divergence>,
    /// The first `max_report` divergences, in (frame, vehicle, topic) order.
    pub divergences: Vec<Divergence>,
}

/// Compares the outputs `produced` by the node of `wiring` with the `recorded` ones of
/// a scenario of `vehicles` vehicles; float fields within `tolerance` are equal.
pub(super) fn compare(
    wiring: &Wiring,
    vehicles: usize,
    recorded: &Recorded,
    produced: &BTreeMap<OutputKey, Output>,
    tolerance: f64,
    max_report: usize,
) -> Comparison {
    // The recording's span per vehicle: up to its last output of the topic every step
    // publishes (a recording cut short has no outputs after that).
    let primary = wiring.primary;
    let end: BTreeMap<u32, u64> = recorded
        .outputs
        .keys()
        .filter(|(_, t, _)| *t == primary)
        .fold(BTreeMap::new(), |mut m, (v, _, f)| {
            let e = m.entry(*v).or_insert(*f);
            *e = (*e).max(*f);
            m
        });
    let mut tally = Tally::new(&wiring.outputs, vehicles, tolerance, max_report);
    for (key, n) in &recorded.duplicates {
        tally.topics.entry(*key).or_default().duplicates = *n;
    }
    let keys: BTreeSet<OutputKey> = recorded
        .outputs
        .keys()
        .chain(produced.keys())
        .copied()
        .collect();
    let mut frames = BTreeSet::new();
    for key in keys {
        let (v, _, frame) = key;
        let after_end = end.get(&v).is_some_and(|e| frame > *e);
        if tally.add(
            key,
            recorded.outputs.get(&key),
            produced.get(&key),
            after_end,
        ) {
            frames.insert((v, frame));
        }
    }
    tally.frames_compared = frames.len() as u64;
    tally.finish()
}

/// The running count of a comparison, one output pair at a time, in any order; it
/// keeps at most about twice `max_report` divergences besides each vehicle's first.
pub(super) struct Tally {
    tolerance: f64,
    max_report: usize,
    /// Set by the caller: distinct (vehicle, frame) pairs touched.
    pub frames_compared: u64,
    pub topics: BTreeMap<(u32, OutputTopic), TopicStats>,
    divergent_outputs: u64,
    first_per_vehicle: BTreeMap<u32, Divergence>,
    divergences: Vec<Divergence>,
}

impl Tally {
    /// Every one of `outputs` of every vehicle starts at zero.
    pub fn new(
        outputs: &[OutputTopic],
        vehicles: usize,
        tolerance: f64,
        max_report: usize,
    ) -> Self {
        Tally {
            tolerance,
            max_report,
            frames_compared: 0,
            topics: (0..vehicles as u32)
                .flat_map(|v| {
                    outputs
                        .iter()
                        .map(move |t| ((v, *t), TopicStats::default()))
                })
                .collect(),
            divergent_outputs: 0,
            first_per_vehicle: BTreeMap::new(),
            divergences: Vec::new(),
        }
    }

    /// One output, recorded and/or produced; a produced one of a frame after the
    /// recording's end is counted apart. Whether it counts towards its (vehicle,
    /// frame) pair.
    pub fn add(
        &mut self,
        key: OutputKey,
        recorded: Option<&Output>,
        produced: Option<&Output>,
        after_end: bool,
    ) -> bool {
        let (v, t, frame) = key;
        let stats = self.topics.entry((v, t)).or_default();
        let (stamp_ns, kind) = match (recorded, produced) {
            (Some(r), Some(p)) => {
                stats.compared += 1;
                // Equal bytes have no differing field (the leaf walk is the cost).
                if r.bytes == p.bytes {
                    stats.identical += 1;
                    return true;
                }
                let fields = diff_fields(
                    t.schema(),
                    &r.bytes,
                    &p.bytes,
                    self.tolerance,
                    &IGNORED_FIELDS,
                );
                if fields.is_empty() {
                    stats.identical += 1;
                    return true;
                }
                stats.divergent += 1;
                (r.stamp_ns, DivergenceKind::Fields(fields))
            }
            (Some(r), None) => {
                stats.missing += 1;
                (r.stamp_ns, DivergenceKind::MissingInResim)
            }
            (None, Some(p)) => {
                if after_end {
                    stats.after_end += 1;
                    return false;
                }
                stats.extra += 1;
                (p.stamp_ns, DivergenceKind::ExtraInResim)
            }
            (None, None) => return false,
        };
        let d = Divergence {
            vehicle: v,
            frame,
            stamp_ns,
            topic: t,
            kind,
        };
        self.divergent_outputs += 1;
        match self.first_per_vehicle.get(&v) {
            Some(f) if order(f) <= order(&d) => {}
            _ => {
                self.first_per_vehicle.insert(v, d.clone());
            }
        }
        self.divergences.push(d);
        if self.divergences.len() > 2 * self.max_report.max(1) {
            self.keep_first();
        }
        true
    }

    /// Keeps the first `max_report` divergences in (frame, vehicle, topic) order.
    fn keep_first(&mut self) {
        self.divergences.sort_by_key(order);
        self.divergences.truncate(self.max_report);
    }

    pub fn finish(mut self) -> Comparison {
        self.keep_first();
        Comparison {
            frames_compared: self.frames_compared,
            topics: self.topics,
            divergent_outputs: self.divergent_outputs,
            first_per_vehicle: self.first_per_vehicle,
            divergences: self.divergences,
        }
    }
}

/// The report order of divergences.
fn order(d: &Divergence) -> (u64, u32, OutputTopic) {
    (d.frame, d.vehicle, d.topic)
}
