//! One consensus process's per-frame logic, without IPC: it hosts the agents
//! `[first, first + count)` of a run in an [`AgentHost`], takes the sim's swarm
//! states, answers with the hosted agents' beacons, joins every process's beacons
//! of the frame ([`SwarmJoin`]) and then steps the agents. The process wrapper
//! (`main.rs`) moves samples between the bus and this node; which agents share a
//! process never reaches the law.
//!
//! For a consensus frame k (every planning period):
//! 1. `swarm/state` of k in → [`ConsensusNode::on_states`] → the hosted beacons of k;
//! 2. the beacon parts of k in (every process's, own included) →
//!    [`ConsensusNode::on_beacons`] → once all have arrived: the hosted commands and
//!    law records of k.

use aviary_interfaces::msgs::{
    AccelerationCommand, AgentState, Beacon, FlockingState, SwarmHeader,
};
use aviary_interfaces::swarm_join::{JoinError, SwarmJoin};

use crate::agent_host::{AgentHost, HostCreateError, HostStepError};
use crate::laws::FlockingSetup;

/// Why a frame could not be served.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum NodeError {
    /// The hosted range does not fit the run.
    #[error(transparent)]
    Create(#[from] HostCreateError),
    /// The sim's states are not one whole slice of the run's agents.
    #[error("swarm/state of frame {frame}: {detail}")]
    States {
        /// The frame.
        frame: u64,
        /// What is wrong.
        detail: String,
    },
    /// A beacon part does not fit the swarm.
    #[error("swarm/beacon: {0}")]
    Beacons(#[from] JoinError),
    /// The agents refused their inputs.
    #[error("step of frame {frame}: {source}")]
    Step {
        /// The frame.
        frame: u64,
        /// Why.
        source: HostStepError,
    },
}

/// What the hosted agents answer at one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutput {
    /// The frame stepped.
    pub frame: u64,
    /// Its sim time [ns].
    pub stamp_ns: u64,
    /// The hosted agents' `(a, α)`, in vehicle order.
    pub commands: Vec<AccelerationCommand>,
    /// The hosted agents' law records, in vehicle order.
    pub records: Vec<FlockingState>,
}

/// The hosted agents of one consensus process.
pub struct ConsensusNode {
    host: AgentHost,
    join: SwarmJoin<Beacon>,
    dt: f64,
    /// Consensus period [frames].
    period: u64,
    /// The hosted states of the frame waiting for its beacons: (frame, stamp, states).
    waiting: Option<(u64, u64, Vec<AgentState>)>,
}

impl ConsensusNode {
    /// The node of agents `[first, first + count)` of `total`, consensus every
    /// `period` frames; at most `max_pending` frames of beacons wait for their parts.
    pub fn new(
        setup: &FlockingSetup,
        first: u32,
        count: u32,
        total: u32,
        period: u64,
        max_pending: usize,
    ) -> Result<Self, NodeError> {
        Ok(ConsensusNode {
            host: AgentHost::new(first, count, total, setup.params, setup.radio)?,
            join: SwarmJoin::new(total, max_pending),
            dt: setup.dt,
            period: period.max(1),
            waiting: None,
        })
    }

    /// The sim's states of `header`'s frame: on a consensus frame, the hosted agents'
    /// beacons to publish (`None` on other frames).
    pub fn on_states(
        &mut self,
        header: &SwarmHeader,
        states: &[AgentState],
    ) -> Result<Option<Vec<Beacon>>, NodeError> {
        let frame = header.header.frame;
        if !frame.is_multiple_of(self.period) {
            return Ok(None);
        }
        let bad = |detail: String| NodeError::States { frame, detail };
        if !header.is_whole() || states.len() != self.host.total() as usize {
            return Err(bad(format!(
                "expected all {} agents in one slice, got part [{}, +{}) of {} elements",
                self.host.total(),
                header.first,
                header.count,
                states.len()
            )));
        }
        let (first, count) = (self.host.first() as usize, self.host.count() as usize);
        let own = states[first..first + count].to_vec();
        let beacons = self
            .host
            .beacons(&own)
            .map_err(|source| NodeError::Step { frame, source })?;
        self.waiting = Some((frame, header.header.stamp_ns, own));
        Ok(Some(beacons))
    }

    /// One beacon part: once every part of the waiting frame is in, the agents step.
    pub fn on_beacons(
        &mut self,
        header: &SwarmHeader,
        part: &[Beacon],
    ) -> Result<Option<StepOutput>, NodeError> {
        self.on_beacons_timed(header, part, &mut None)
    }

    /// [`ConsensusNode::on_beacons`], noting in `joined_at` when the step's last part
    /// was joined (before the agents step), for the process's timing.
    pub fn on_beacons_timed(
        &mut self,
        header: &SwarmHeader,
        part: &[Beacon],
        joined_at: &mut Option<std::time::Instant>,
    ) -> Result<Option<StepOutput>, NodeError> {
        let Some((_, all)) = self.join.push(header, part)? else {
            return Ok(None);
        };
        *joined_at = Some(std::time::Instant::now());
        let frame = header.header.frame;
        let Some((wframe, stamp_ns, own)) = self.waiting.take() else {
            return Ok(None);
        };
        if wframe != frame {
            // Beacons of a frame whose states this process has not seen yet cannot
            // happen (every process answers the same states); keep waiting.
            self.waiting = Some((wframe, stamp_ns, own));
            return Ok(None);
        }
        let (commands, records) = self
            .host
            .step(frame / self.period, &own, &all, self.dt)
            .map_err(|source| NodeError::Step { frame, source })?;
        Ok(Some(StepOutput {
            frame,
            stamp_ns,
            commands,
            records,
        }))
    }

    /// The hosted range `(first, count, total)`.
    pub fn range(&self) -> (u32, u32, u32) {
        (self.host.first(), self.host.count(), self.host.total())
    }
}
