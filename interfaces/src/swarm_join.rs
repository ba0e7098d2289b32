//! Joining the parts of a swarm slice topic. Each publisher of a swarm topic (one per
//! consensus process) sends the contiguous part `[first, first + count)` of the
//! agents it hosts; a reader collects the parts of each frame until they cover
//! `[0, total)` and then has the whole frame, in vehicle order, whatever the grouping.

use std::collections::BTreeMap;

use crate::msgs::{
    AccelerationCommand, AgentState, Beacon, CloudHeader, FlockingState, Header, Point, Stamped,
    SwarmHeader,
};

/// The user header of a slice topic, as generic code sees it.
pub trait SliceHeader: Stamped + Copy {
    /// The agent range `(first, count, total)` of a swarm part; `None` for a slice
    /// that is not split by agent (a point cloud).
    fn part(&self) -> Option<(u32, u32, u32)>;
    /// This header as the header of the joined, whole slice.
    fn whole(&self) -> Self;
}

impl SliceHeader for CloudHeader {
    fn part(&self) -> Option<(u32, u32, u32)> {
        None
    }
    fn whole(&self) -> Self {
        *self
    }
}

impl SliceHeader for SwarmHeader {
    fn part(&self) -> Option<(u32, u32, u32)> {
        Some((self.first, self.count, self.total))
    }
    fn whole(&self) -> Self {
        SwarmHeader {
            first: 0,
            count: self.total,
            ..*self
        }
    }
}

/// An element of a slice topic, as generic code sees it.
pub trait SliceElement: Copy {
    /// The agent the element belongs to (`None`: not per agent, a point).
    fn vehicle(&self) -> Option<u32>;
    /// The slice as points, if these are points (for cloud-specific consumers).
    fn as_points(_elements: &[Self]) -> Option<&[Point]> {
        None
    }
}

impl SliceElement for Point {
    fn vehicle(&self) -> Option<u32> {
        None
    }
    fn as_points(elements: &[Self]) -> Option<&[Point]> {
        Some(elements)
    }
}

macro_rules! agent_element {
    ($($t:ty),*) => {$(
        impl SliceElement for $t {
            fn vehicle(&self) -> Option<u32> {
                Some(self.vehicle)
            }
        }
    )*};
}
agent_element!(AgentState, Beacon, AccelerationCommand, FlockingState);

/// A part that does not fit the swarm it claims to belong to.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum JoinError {
    #[error("part [{first}, {first}+{count}) of {total} agents does not fit a swarm of {agents}")]
    OutOfRange {
        first: u32,
        count: u32,
        total: u32,
        agents: u32,
    },
    #[error("part [{first}, {first}+{count}) has {len} elements")]
    Length { first: u32, count: u32, len: usize },
    #[error("element {index} of part [{first}, …) is vehicle {got}, expected {expected}")]
    Vehicle {
        first: u32,
        index: usize,
        got: u32,
        expected: u32,
    },
    #[error("agents [{first}, {first}+{count}) of frame {frame} arrived twice")]
    Overlap { frame: u64, first: u32, count: u32 },
    #[error("{pending} frames are incomplete (the oldest is {oldest}): a publisher of the swarm topic stopped")]
    TooManyPending { pending: usize, oldest: u64 },
    #[error("a part of frame {frame} came after that frame was complete")]
    Late { frame: u64 },
}

/// One frame being joined.
struct Partial<E> {
    header: SwarmHeader,
    elements: Vec<E>,
    /// Which agents have arrived.
    have: Vec<bool>,
    missing: u32,
}

/// Collects the parts of each frame of one swarm topic of `agents` agents.
pub struct SwarmJoin<E> {
    agents: u32,
    pending: BTreeMap<u64, Partial<E>>,
    /// Most incomplete frames kept before the topic is declared broken.
    max_pending: usize,
    /// Frames below this one are complete (a part for them is late).
    done_below: u64,
}

impl<E: SliceElement + Default> SwarmJoin<E> {
    /// A join for `agents` agents that keeps at most `max_pending` incomplete frames.
    pub fn new(agents: u32, max_pending: usize) -> Self {
        SwarmJoin {
            agents,
            pending: BTreeMap::new(),
            max_pending: max_pending.max(1),
            done_below: 0,
        }
    }

    /// Adds one part. Returns the frame's whole header and elements once its last
    /// part arrived (frames complete in frame order for in-order publishers; a
    /// frame may complete while an older one still waits).
    pub fn push(
        &mut self,
        header: &SwarmHeader,
        elements: &[E],
    ) -> Result<Option<(SwarmHeader, Vec<E>)>, JoinError> {
        let (first, count, total) = (header.first, header.count, header.total);
        if total != self.agents || first.checked_add(count).is_none_or(|end| end > total) {
            return Err(JoinError::OutOfRange {
                first,
                count,
                total,
                agents: self.agents,
            });
        }
        if elements.len() != count as usize {
            return Err(JoinError::Length {
                first,
                count,
                len: elements.len(),
            });
        }
        for (index, e) in elements.iter().enumerate() {
            let expected = first + index as u32;
            if let Some(got) = e.vehicle() {
                if got != expected {
                    return Err(JoinError::Vehicle {
                        first,
                        index,
                        got,
                        expected,
                    });
                }
            }
        }
        let frame = header.header.frame;
        if frame < self.done_below && !self.pending.contains_key(&frame) {
            return Err(JoinError::Late { frame });
        }
        if header.is_whole() && !self.pending.contains_key(&frame) {
            self.done_below = self.done_below.max(frame + 1);
            return Ok(Some((whole_header(header), elements.to_vec())));
        }
        let agents = self.agents as usize;
        let p = self.pending.entry(frame).or_insert_with(|| Partial {
            header: whole_header(header),
            elements: vec![E::default(); agents],
            have: vec![false; agents],
            missing: total,
        });
        let range = first as usize..(first + count) as usize;
        if p.have[range.clone()].iter().any(|h| *h) {
            return Err(JoinError::Overlap {
                frame,
                first,
                count,
            });
        }
        p.elements[range.clone()].copy_from_slice(elements);
        p.have[range].iter_mut().for_each(|h| *h = true);
        p.missing -= count;
        if p.missing == 0 {
            let done = self.pending.remove(&frame);
            self.done_below = self.done_below.max(frame + 1);
            return Ok(done.map(|p| (p.header, p.elements)));
        }
        if self.pending.len() > self.max_pending {
            let oldest = self.pending.keys().next().copied().unwrap_or(frame);
            return Err(JoinError::TooManyPending {
                pending: self.pending.len(),
                oldest,
            });
        }
        Ok(None)
    }

    /// Frames waiting for parts.
    pub fn incomplete(&self) -> usize {
        self.pending.len()
    }
}

fn whole_header(h: &SwarmHeader) -> SwarmHeader {
    SwarmHeader {
        header: Header { seq: 0, ..h.header },
        ..h.whole()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn part(frame: u64, first: u32, count: u32, total: u32) -> (SwarmHeader, Vec<Beacon>) {
        let h = SwarmHeader::part(
            Header::new(u32::MAX, frame, frame * 10, 0),
            first,
            count,
            total,
        );
        let e = (first..first + count)
            .map(|v| Beacon {
                vehicle: v,
                position: [v as f64, 0.0, 0.0],
                ..Default::default()
            })
            .collect();
        (h, e)
    }

    #[test]
    fn parts_in_any_order_join_to_the_same_frame() {
        let mut whole = SwarmJoin::<Beacon>::new(10, 4);
        let (h, e) = part(3, 0, 10, 10);
        let (wh, we) = whole.push(&h, &e).unwrap().unwrap();
        for order in [[0, 1, 2], [2, 0, 1], [1, 2, 0]] {
            let parts = [part(3, 0, 4, 10), part(3, 4, 4, 10), part(3, 8, 2, 10)];
            let mut j = SwarmJoin::<Beacon>::new(10, 4);
            let mut out = None;
            for (k, i) in order.iter().enumerate() {
                let r = j.push(&parts[*i].0, &parts[*i].1).unwrap();
                assert_eq!(r.is_some(), k == 2);
                out = out.or(r);
            }
            let (h2, e2) = out.unwrap();
            assert_eq!(h2, wh);
            assert_eq!(e2, we);
            assert!(h2.is_whole());
        }
    }

    #[test]
    fn bad_parts_are_named() {
        let mut j = SwarmJoin::<Beacon>::new(10, 2);
        let (h, e) = part(1, 8, 4, 12);
        assert!(matches!(j.push(&h, &e), Err(JoinError::OutOfRange { .. })));
        let (h, mut e) = part(1, 0, 4, 10);
        e[2].vehicle = 7;
        assert!(matches!(
            j.push(&h, &e),
            Err(JoinError::Vehicle { index: 2, .. })
        ));
        let (h, e) = part(1, 0, 4, 10);
        assert!(j.push(&h, &e).unwrap().is_none());
        assert!(matches!(j.push(&h, &e), Err(JoinError::Overlap { .. })));
        let (h, e) = part(1, 0, 4, 10);
        assert!(matches!(j.push(&h, &e[..3]), Err(JoinError::Length { .. })));
        let (h, e) = part(2, 0, 4, 10);
        j.push(&h, &e).unwrap();
        let (h, e) = part(3, 0, 4, 10);
        let err = j.push(&h, &e).unwrap_err();
        assert!(err.to_string().contains("stopped"), "{err}");
    }
}
