//! The swarm scene (`/foxglove/swarm`): every agent of a `swarm/state` frame in one
//! entity, coloured by the flags its `swarm/beacon` of the same frame carries.
//!
//! Both topics are whole joined slices, one message per frame (the recorder and the
//! view join the consensus processes' parts), laid out as the recorder writes them
//! after the CDR header: a [`SwarmHeader`], a `u32` count, padding to the element's
//! alignment, then the elements in vehicle order.
//!
//! A state frame waits until the beacon stream has reached its frame (the recorder
//! drains one topic after the other while the run goes on), then takes the flags of the
//! latest beacon frame at or before it: what `/foxglove/swarm` shows does not depend on
//! drain timing. The lockstep bounds the wait: the consensus publishes the beacons of a
//! frame before the sim can step past it.

use std::collections::VecDeque;

use aviary_interfaces::msgs::{AgentState, Beacon, SwarmHeader};
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::zero_copy::{from_bytes, PlainOldDataWithoutPadding};
use foxglove::messages::SceneUpdate;

use crate::{channels, convert, emit, scene, Rejection};

/// Beacon frames kept to colour state frames that come late.
const BEACON_HISTORY: usize = 32;

/// One state frame waiting for its beacons: the agents' bytes as received.
struct PendingFrame {
    log_time_ns: u64,
    frame: u64,
    stamp_ns: u64,
    agents: Vec<u8>,
}

/// The flags of one beacon frame, by vehicle index.
struct BeaconFlags {
    frame: u64,
    flags: Vec<u32>,
}

/// Where the header, count and elements of a swarm slice payload are.
pub(crate) struct SwarmSlice<'a> {
    pub header: SwarmHeader,
    /// The elements' bytes, `count × size_of::<E>()`.
    pub elements: &'a [u8],
}

/// Offset of the first element of a slice of `E` in a payload (no CDR header): the
/// header, the `u32` count, then padding to `E`'s alignment (CDR counts alignment from
/// the end of the 4-byte encapsulation header, i.e. from the payload's start).
pub(crate) fn elements_offset<E>() -> usize {
    let at = size_of::<SwarmHeader>() + 4;
    at.next_multiple_of(align_of::<E>())
}

/// Splits a whole swarm slice of `kind` (elements `E`); the error names the channel.
pub(crate) fn split_slice<E: PlainOldDataWithoutPadding>(
    kind: TopicKind,
    payload: &[u8],
) -> Result<SwarmSlice<'_>, Rejection> {
    let reject = |reason: String| Rejection {
        channel: channels::raw_topic(kind, None),
        reason,
    };
    let hsize = size_of::<SwarmHeader>();
    let (Some(header), Some(count)) = (
        payload.get(..hsize).and_then(from_bytes::<SwarmHeader>),
        payload
            .get(hsize..hsize + 4)
            .and_then(|b| <[u8; 4]>::try_from(b).ok())
            .map(u32::from_le_bytes),
    ) else {
        return Err(reject(format!(
            "truncated: {} bytes, a swarm slice starts with a {hsize}-byte SwarmHeader and a \
             4-byte count",
            payload.len()
        )));
    };
    let start = elements_offset::<E>();
    let want = (count as usize)
        .checked_mul(size_of::<E>())
        .and_then(|b| b.checked_add(start));
    if want != Some(payload.len()) {
        return Err(reject(format!(
            "{} bytes for a count of {count} elements of {} bytes: want {}",
            payload.len(),
            size_of::<E>(),
            want.map_or_else(|| "more than fits in memory".to_string(), |w| w.to_string())
        )));
    }
    if !(header.first == 0 && header.count == count && header.total == count) {
        return Err(reject(format!(
            "not a whole frame: agents {}..{} of {} with {count} elements",
            header.first,
            u64::from(header.first) + u64::from(header.count),
            header.total
        )));
    }
    Ok(SwarmSlice {
        header,
        elements: &payload[start..],
    })
}

/// The `/foxglove/swarm` channel's state: the prebuilt message, the state frames
/// waiting for their beacons and the recent beacon flags.
pub(crate) struct SwarmOut {
    pub channel: usize,
    msg: SceneUpdate,
    agents: Vec<AgentState>,
    pending: VecDeque<PendingFrame>,
    /// Frames waiting past this are published with the flags known (beacons stalled or
    /// absent; never in a lockstep recording).
    max_pending: usize,
    /// Recent beacon frames, by frame.
    beacons: VecDeque<BeaconFlags>,
    /// The latest beacon frame seen.
    beacon_frame: Option<u64>,
    /// Buffers of published frames and dropped beacon frames, reused.
    spare_agents: Vec<Vec<u8>>,
    spare_flags: Vec<Vec<u32>>,
}

impl SwarmOut {
    /// `planning_per_state`: state frames per beacon frame (the rates' ratio, ≥ 1).
    pub fn new(channel: usize, planning_per_state: usize) -> Self {
        SwarmOut {
            channel,
            msg: scene::swarm_update(),
            agents: Vec::new(),
            pending: VecDeque::new(),
            max_pending: 16 + 2 * planning_per_state.clamp(1, 1024),
            beacons: VecDeque::with_capacity(BEACON_HISTORY + 1),
            beacon_frame: None,
            spare_agents: Vec::new(),
            spare_flags: Vec::new(),
        }
    }

    /// Queues a `swarm/state` frame (checked whole; the error names the channel).
    pub fn push_state(&mut self, log_time_ns: u64, payload: &[u8]) -> Result<(), Rejection> {
        let s = split_slice::<AgentState>(TopicKind::SwarmState, payload)?;
        let mut agents = self.spare_agents.pop().unwrap_or_default();
        agents.clear();
        agents.extend_from_slice(s.elements);
        self.pending.push_back(PendingFrame {
            log_time_ns,
            frame: s.header.header.frame,
            stamp_ns: s.header.header.stamp_ns,
            agents,
        });
        Ok(())
    }

    /// Keeps the flags of a `swarm/beacon` frame (checked whole).
    pub fn push_beacons(&mut self, payload: &[u8]) -> Result<(), Rejection> {
        let s = split_slice::<Beacon>(TopicKind::Beacon, payload)?;
        let frame = s.header.header.frame;
        let mut flags = self.spare_flags.pop().unwrap_or_default();
        flags.clear();
        flags.extend(
            s.elements
                .chunks_exact(size_of::<Beacon>())
                .map(|b| from_bytes::<Beacon>(b).map_or(0, |b| b.flags)),
        );
        // Frames come in order; one out of order is kept sorted all the same.
        let at = self.beacons.partition_point(|b| b.frame <= frame);
        self.beacons.insert(at, BeaconFlags { frame, flags });
        if self.beacons.len() > BEACON_HISTORY {
            if let Some(old) = self.beacons.pop_front() {
                self.spare_flags.push(old.flags);
            }
        }
        self.beacon_frame = Some(self.beacon_frame.map_or(frame, |f| f.max(frame)));
        Ok(())
    }

    /// Publishes the waiting state frames the beacons have reached (`all`: every one).
    pub fn flush<E>(
        &mut self,
        all: bool,
        buf: &mut Vec<u8>,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        while let Some(front) = self.pending.front() {
            let reached = self.beacon_frame.is_some_and(|b| b >= front.frame);
            if !(all || reached || self.pending.len() > self.max_pending) {
                return Ok(());
            }
            let Some(f) = self.pending.pop_front() else {
                return Ok(());
            };
            let res = self.publish(&f, buf, out);
            self.spare_agents.push(f.agents);
            res?;
        }
        Ok(())
    }

    fn publish<E>(
        &mut self,
        f: &PendingFrame,
        buf: &mut Vec<u8>,
        out: &mut impl FnMut(usize, u64, &[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        self.agents.clear();
        self.agents.extend(
            f.agents
                .chunks_exact(size_of::<AgentState>())
                .filter_map(from_bytes::<AgentState>),
        );
        // The latest beacon frame at or before this one (none: no flags known).
        let flags: &[u32] = self
            .beacons
            .iter()
            .rev()
            .find(|b| b.frame <= f.frame)
            .map_or(&[], |b| &b.flags);
        scene::set_swarm(
            &mut self.msg,
            convert::timestamp(f.stamp_ns),
            &self.agents,
            |i| flags.get(i).copied().unwrap_or(0),
        );
        emit(buf, self.channel, f.log_time_ns, &self.msg, out)
    }
}
