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

    // Every listed topic of every vehicle, and any other topic with something in it.
    let mut topics: BTreeMap<(u32, OutputTopic), TopicStats> = (0..vehicles as u32)
        .flat_map(|v| {
            wiring
                .outputs
                .iter()
                .map(move |t| ((v, *t), TopicStats::default()))
        })
        .collect();
    for (key, n) in &recorded.duplicates {
        topics.entry(*key).or_default().duplicates = *n;
    }
    let keys: BTreeSet<OutputKey> = recorded
        .outputs
        .keys()
        .chain(produced.keys())
        .copied()
        .collect();
    let mut frames = BTreeSet::new();
    let mut all = Vec::new();
    for key in keys {
        let (v, t, frame) = key;
        let stats = topics.entry((v, t)).or_default();
        let kind = match (recorded.outputs.get(&key), produced.get(&key)) {
            (Some(r), Some(p)) => {
                stats.compared += 1;
                let fields =
                    diff_fields(t.schema(), &r.bytes, &p.bytes, tolerance, &IGNORED_FIELDS);
                if fields.is_empty() {
                    stats.identical += 1;
                    frames.insert((v, frame));
                    continue;
                }
                stats.divergent += 1;
                (r.stamp_ns, DivergenceKind::Fields(fields))
            }
            (Some(r), None) => {
                stats.missing += 1;
                (r.stamp_ns, DivergenceKind::MissingInResim)
            }
            (None, Some(p)) => {
                if end.get(&v).is_some_and(|e| frame > *e) {
                    stats.after_end += 1;
                    continue;
                }
                stats.extra += 1;
                (p.stamp_ns, DivergenceKind::ExtraInResim)
            }
            (None, None) => continue,
        };
        frames.insert((v, frame));
        all.push(Divergence {
            vehicle: v,
            frame,
            stamp_ns: kind.0,
            topic: t,
            kind: kind.1,
        });
    }
    all.sort_by_key(|d| (d.frame, d.vehicle, d.topic));
    let mut first_per_vehicle = BTreeMap::new();
    for d in &all {
        first_per_vehicle
            .entry(d.vehicle)
            .or_insert_with(|| d.clone());
    }
    let divergent_outputs = all.len() as u64;
    all.truncate(max_report);
    Comparison {
        frames_compared: frames.len() as u64,
        topics,
        divergent_outputs,
        first_per_vehicle,
        divergences: all,
    }
}
