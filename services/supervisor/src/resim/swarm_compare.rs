//! A consensus resim, streamed: the recording is read once, in file order; each
//! recorded `swarm/state` frame runs the [`ConsensusGroup`] at once, and each
//! recorded element of `swarm/beacon`, `swarm/flocking` and `swarm/acceleration` waits
//! with its frame's produced outputs until the frame is whole, then the pair is
//! compared and dropped. So a 1,000-agent recording of gigabytes is compared in the
//! memory of a few frames.
//!
//! A frame is compared once every output the resim produced for it has its recorded
//! counterpart, or once the states have run `window` frames past it (the recorder may
//! write a message late, never more than its lag bound, `lockstep.max_lag_frames`),
//! or at the end of the file. A recorded element of a frame already compared is an
//! error, never a silent miss.

use std::collections::btree_map::Entry;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use aviary_interfaces::msgs::{AgentState, SwarmHeader};
use aviary_interfaces::topics::{Scope, TopicKind, TopicSpec};
use aviary_interfaces::zero_copy::{as_bytes, from_bytes, PlainOldDataWithoutPadding};
use aviary_recorder::decode_slice_cdr;

use super::compare::{Comparison, Tally};
use super::inputs::OutputTopic;
use super::recorded::{channel_error, Output};
use super::{ResimError, ResimService};
use crate::consensus_group::{ConsensusGroup, GroupStep};
use crate::recording::{ChannelMessage, RecordingFile};

/// The outputs a consensus resim compares, in report order.
pub(super) const OUTPUTS: [OutputTopic; 3] = [
    OutputTopic::Acceleration,
    OutputTopic::Flocking,
    OutputTopic::Beacon,
];

/// What a consensus resim read and found.
pub(super) struct SwarmComparison {
    /// `swarm/state` frames fed.
    pub inputs: u64,
    pub comparison: Comparison,
}

/// One frame waiting to be compared.
#[derive(Default)]
struct Pending {
    recorded: BTreeMap<(u32, OutputTopic), Output>,
    /// `None` until its states were run.
    produced: Option<BTreeMap<(u32, OutputTopic), Output>>,
    /// Produced outputs without their recorded counterpart yet.
    unmatched: usize,
}

/// Streams `file` through the consensus processes `group` and compares (module doc); frames are compared
/// `window` frames after their states at the latest.
pub(super) fn compare_swarm(
    file: &RecordingFile,
    group: &mut ConsensusGroup,
    window: u64,
    tolerance: f64,
    max_report: usize,
) -> Result<SwarmComparison, ResimError> {
    let path = file.path.as_path();
    let mcap_err = |source| ResimError::Mcap {
        path: path.to_path_buf(),
        source,
    };
    let agents = group.agents();
    let mut s = Stream {
        path,
        agents,
        pending: BTreeMap::new(),
        done_below: 0,
        tally: Tally::new(&OUTPUTS, agents as usize, tolerance, max_report),
        last_recorded: None,
    };
    let mut checked = BTreeSet::new();
    let mut inputs = 0u64;
    let mut last_state = None;
    for m in file.messages().map_err(mcap_err)? {
        let m = m.map_err(mcap_err)?;
        let Some(spec) = m.channel.spec.filter(|s| s.scope == Scope::Swarm) else {
            continue;
        };
        let output = OutputTopic::of_kind(spec.kind);
        if spec.kind != TopicKind::SwarmState && output.is_none() {
            continue;
        }
        if checked.insert(m.channel.id) {
            m.channel.check().map_err(|e| channel_error(path, e))?;
        }
        let (header, raw) = s.part(&m, spec)?;
        let frame = header.header.frame;
        match output {
            None => {
                let states: Vec<AgentState> = raw.iter().filter_map(|b| from_bytes(b)).collect();
                if !header.is_whole() || states.len() != agents as usize {
                    return Err(s.bad(&m, frame, "expected every agent's state in one slice"));
                }
                inputs += 1;
                last_state = Some(frame);
                let step = group.on_states(&header, &states)?;
                s.produced(frame, agent_outputs(&step));
            }
            Some(topic) => s.recorded(&m, topic, &header, raw)?,
        }
        if let Some(last) = last_state {
            s.compare_ready(last.saturating_sub(window));
        }
    }
    if inputs == 0 {
        return Err(ResimError::NoInputs {
            path: path.to_path_buf(),
            channel: format!("/{}", TopicKind::SwarmState.spec().pattern),
            service: ResimService::Consensus,
        });
    }
    s.compare_ready(u64::MAX);
    Ok(SwarmComparison {
        inputs,
        comparison: s.tally.finish(),
    })
}

/// The running state of [`compare_swarm`].
struct Stream<'a> {
    path: &'a Path,
    agents: u32,
    pending: BTreeMap<u64, Pending>,
    /// Frames below this one are compared.
    done_below: u64,
    tally: Tally,
    /// The last frame with a recorded command (the recording's span).
    last_recorded: Option<u64>,
}

impl Stream<'_> {
    /// A recorded slice part: its header and its elements' bytes, checked against the
    /// swarm.
    fn part<'m>(
        &self,
        m: &'m ChannelMessage<'_>,
        spec: &'static TopicSpec,
    ) -> Result<(SwarmHeader, Vec<&'m [u8]>), ResimError> {
        let decoded = aviary_interfaces::with_message_type!(spec.kind, _T => None,
        slice E, H => decode_slice_cdr::<E, H>(&m.data).and_then(|(h, raw, n)| {
            // Every swarm row's header is a SwarmHeader.
            Some((from_bytes::<SwarmHeader>(as_bytes(&h))?, raw, n, size_of::<E>()))
        }));
        let Some((h, raw, n, size)) = decoded else {
            return Err(self.bad(m, 0, "does not decode as a swarm slice"));
        };
        let in_range =
            h.total == self.agents && h.first.checked_add(h.count).is_some_and(|e| e <= h.total);
        if !in_range || n != h.count as usize {
            return Err(self.bad(
                m,
                h.header.frame,
                &format!(
                    "part [{}, +{}) of {} with {n} elements, the scenario has {} agents",
                    h.first, h.count, h.total, self.agents
                ),
            ));
        }
        Ok((h, raw.chunks_exact(size).collect()))
    }

    fn bad(&self, m: &ChannelMessage<'_>, frame: u64, detail: &str) -> ResimError {
        ResimError::SwarmSlice {
            path: self.path.to_path_buf(),
            channel: m.channel.name.clone(),
            frame,
            detail: detail.to_string(),
        }
    }

    /// The resim's outputs of `frame`.
    fn produced(&mut self, frame: u64, outputs: Vec<(u32, OutputTopic, Output)>) {
        if outputs.is_empty() && !self.pending.contains_key(&frame) {
            return;
        }
        let p = self.pending.entry(frame).or_default();
        let mut produced = BTreeMap::new();
        for (agent, topic, out) in outputs {
            if !p.recorded.contains_key(&(agent, topic)) {
                p.unmatched += 1;
            }
            produced.insert((agent, topic), out);
        }
        p.produced = Some(produced);
    }

    /// A recorded part of `topic`.
    fn recorded(
        &mut self,
        m: &ChannelMessage<'_>,
        topic: OutputTopic,
        header: &SwarmHeader,
        raw: Vec<&[u8]>,
    ) -> Result<(), ResimError> {
        let frame = header.header.frame;
        if frame < self.done_below && !self.pending.contains_key(&frame) {
            return Err(ResimError::LateOutput {
                path: self.path.to_path_buf(),
                channel: m.channel.name.clone(),
                frame,
            });
        }
        if topic == OutputTopic::Acceleration {
            self.last_recorded = Some(self.last_recorded.map_or(frame, |l| l.max(frame)));
        }
        let p = self.pending.entry(frame).or_default();
        for (k, bytes) in raw.into_iter().enumerate() {
            let agent = header.first + k as u32;
            match p.recorded.entry((agent, topic)) {
                Entry::Occupied(_) => {
                    self.tally
                        .topics
                        .entry((agent, topic))
                        .or_default()
                        .duplicates += 1;
                }
                Entry::Vacant(e) => {
                    e.insert(Output {
                        stamp_ns: header.header.stamp_ns,
                        bytes: bytes.to_vec(),
                    });
                    if p.produced
                        .as_ref()
                        .is_some_and(|o| o.contains_key(&(agent, topic)))
                    {
                        p.unmatched -= 1;
                    }
                }
            }
        }
        Ok(())
    }

    /// Compares the oldest frames while they are whole or below `force_below`.
    fn compare_ready(&mut self, force_below: u64) {
        while let Some(mut entry) = self.pending.first_entry() {
            let frame = *entry.key();
            let p = entry.get();
            let whole = p.produced.is_some() && p.unmatched == 0;
            if !whole && frame >= force_below {
                return;
            }
            let p = std::mem::take(entry.get_mut());
            entry.remove();
            self.done_below = frame + 1;
            let produced = p.produced.unwrap_or_default();
            // Only at the end is it known that nothing later was recorded.
            let after_end = force_below == u64::MAX && self.last_recorded.is_none_or(|l| frame > l);
            let keys: BTreeSet<(u32, OutputTopic)> =
                p.recorded.keys().chain(produced.keys()).copied().collect();
            let mut touched = BTreeSet::new();
            for (agent, topic) in keys {
                let key = (agent, topic, frame);
                let (r, o) = (
                    p.recorded.get(&(agent, topic)),
                    produced.get(&(agent, topic)),
                );
                if self.tally.add(key, r, o, after_end) {
                    touched.insert(agent);
                }
            }
            self.tally.frames_compared += touched.len() as u64;
        }
    }
}

/// The outputs of a step, one per agent and topic.
fn agent_outputs(step: &GroupStep) -> Vec<(u32, OutputTopic, Output)> {
    let mut out = Vec::new();
    split(&mut out, OutputTopic::Beacon, &step.beacons);
    split(&mut out, OutputTopic::Flocking, &step.records);
    split(&mut out, OutputTopic::Acceleration, &step.commands);
    out
}

/// One output per element of each part.
fn split<E: PlainOldDataWithoutPadding>(
    out: &mut Vec<(u32, OutputTopic, Output)>,
    topic: OutputTopic,
    parts: &[(SwarmHeader, Vec<E>)],
) {
    for (h, elements) in parts {
        out.extend(elements.iter().enumerate().map(|(k, e)| {
            let output = Output {
                stamp_ns: h.header.stamp_ns,
                bytes: as_bytes(e).to_vec(),
            };
            (h.first + k as u32, topic, output)
        }));
    }
}
