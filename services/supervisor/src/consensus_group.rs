//! Every consensus process of a swarm scenario, in one thread: one [`ConsensusNode`]
//! per process of `[consensus] agents_per_process`, the code the processes run, built
//! as they build it. Each frame's `swarm/state` goes to every node; each answers with
//! its agents' beacons; every node is handed every beacon part, as the bus hands them
//! to every process, and then steps its agents. What comes out is what the processes
//! publish, part by part. `aviary resim --service consensus` and the in-process runner
//! use it.

use aviary_consensus::consensus_node::{ConsensusNode, NodeError};
use aviary_consensus::laws::{self, flocking_setup};
use aviary_interfaces::msgs::{
    AccelerationCommand, AgentState, Beacon, FlockingState, Header, SwarmHeader, RUN_LEVEL,
};
use aviary_interfaces::scenario::{Scenario, ScenarioError};

/// Why the consensus processes of a scenario could not be built or stepped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ConsensusGroupError {
    #[error("the scenario has no consensus role (no `[consensus]` table)")]
    NotASwarm,
    #[error("`[strategy] kind = \"{0}\"` is not a multi-agent law")]
    NoLaw(String),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("consensus node: {0}")]
    Node(#[from] NodeError),
}

/// What the consensus processes publish at one frame: each process's part of each
/// topic, in process order (empty on a frame that is not a consensus frame).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GroupStep {
    /// `swarm/beacon`.
    pub beacons: Vec<(SwarmHeader, Vec<Beacon>)>,
    /// `swarm/flocking`.
    pub records: Vec<(SwarmHeader, Vec<FlockingState>)>,
    /// `swarm/acceleration`.
    pub commands: Vec<(SwarmHeader, Vec<AccelerationCommand>)>,
}

/// The consensus processes of a swarm scenario (module doc).
pub struct ConsensusGroup {
    nodes: Vec<ConsensusNode>,
    agents: u32,
}

impl ConsensusGroup {
    /// The nodes of `scenario`'s consensus processes (the law's whole check included).
    pub fn new(scenario: &Scenario) -> Result<Self, ConsensusGroupError> {
        if !scenario.is_swarm() {
            return Err(ConsensusGroupError::NotASwarm);
        }
        if scenario.strategy.kind != laws::FLOCKING {
            return Err(ConsensusGroupError::NoLaw(scenario.strategy.kind.clone()));
        }
        let setup = flocking_setup(scenario)?;
        let agents = scenario.vehicles.len() as u32;
        let period = scenario.period_frames(scenario.rates.planning_hz);
        // Every part is handed over at once: nothing waits for another frame.
        let nodes = scenario
            .consensus_groups()
            .into_iter()
            .map(|(first, count)| ConsensusNode::new(&setup, first, count, agents, period, 2))
            .collect::<Result<_, _>>()?;
        Ok(ConsensusGroup { nodes, agents })
    }

    /// The agents of the swarm.
    pub fn agents(&self) -> u32 {
        self.agents
    }

    /// The consensus processes.
    pub fn processes(&self) -> usize {
        self.nodes.len()
    }

    /// The frame of `states` (every agent's, one whole slice): what each process
    /// publishes in answer.
    pub fn on_states(
        &mut self,
        header: &SwarmHeader,
        states: &[AgentState],
    ) -> Result<GroupStep, ConsensusGroupError> {
        let (frame, stamp_ns) = (header.header.frame, header.header.stamp_ns);
        let part = |(first, count, total): (u32, u32, u32)| {
            SwarmHeader::part(
                Header::new(RUN_LEVEL, frame, stamp_ns, 0),
                first,
                count,
                total,
            )
        };
        let mut step = GroupStep::default();
        for node in &mut self.nodes {
            if let Some(beacons) = node.on_states(header, states)? {
                step.beacons.push((part(node.range()), beacons));
            }
        }
        for node in &mut self.nodes {
            for (h, beacons) in &step.beacons {
                if let Some(out) = node.on_beacons(h, beacons)? {
                    let h = part(node.range());
                    step.records.push((h, out.records));
                    step.commands.push((h, out.commands));
                }
            }
        }
        Ok(step)
    }
}
