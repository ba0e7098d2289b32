//! Running the service's pure node — the same code the service process runs — over the
//! recorded inputs in playing order: each input is pushed, then every output the node
//! has ready for that vehicle is taken. [`ReplayNode`] is that loop's view of a node:
//! [`ControlReplay`] here, and [`StrategyReplay`](super::strategy_replay::StrategyReplay)
//! for the planning role of any strategy.

use std::collections::BTreeMap;

use aviary_control::node::ControlNode;
use aviary_interfaces::msgs::Header;
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::zero_copy::as_bytes;

use super::inputs::{Input, OutputTopic};
use super::recorded::{Output, OutputKey};
use super::wiring::Wiring;
use super::ResimError;

/// Outputs by (vehicle, topic, frame).
pub(super) type Outputs = BTreeMap<OutputKey, Output>;

/// A service's pure node as a resim drives it.
pub(super) trait ReplayNode {
    /// What it is fed and what of it is compared.
    fn wiring(&self) -> &Wiring;

    /// Pushes `input` of vehicle `v` (inputs it does not read are skipped), then puts
    /// every output it has ready for `v` into `out`.
    fn feed(&mut self, v: usize, input: &Input, out: &mut Outputs) -> Result<(), ResimError>;
}

/// Feeds `inputs` (`(log time, vehicle, input)`, in playing order) to `node`; every
/// output it produces, by (vehicle, topic, frame).
pub(super) fn run_node<N: ReplayNode>(
    node: &mut N,
    inputs: &[(u64, usize, Input)],
) -> Result<Outputs, ResimError> {
    let mut out = BTreeMap::new();
    for (_, v, input) in inputs {
        node.feed(*v, input, &mut out)?;
    }
    Ok(out)
}

/// Stores output `bytes` of vehicle `v` on `topic` under its header's frame.
pub(super) fn put(out: &mut Outputs, v: usize, topic: OutputTopic, header: &Header, bytes: &[u8]) {
    out.insert(
        (v as u32, topic, header.frame),
        Output {
            stamp_ns: header.stamp_ns,
            bytes: bytes.to_vec(),
        },
    );
}

/// The tracking controller (`ControlNode`): state + reference → command.
pub(super) struct ControlReplay {
    node: ControlNode,
    wiring: Wiring,
}

impl ControlReplay {
    /// The control node of `scenario`.
    pub fn new(scenario: &Scenario) -> Result<Self, ResimError> {
        Ok(ControlReplay {
            node: ControlNode::new(scenario)?,
            wiring: Wiring::control(),
        })
    }
}

impl ReplayNode for ControlReplay {
    fn wiring(&self) -> &Wiring {
        &self.wiring
    }

    fn feed(&mut self, v: usize, input: &Input, out: &mut Outputs) -> Result<(), ResimError> {
        match input {
            Input::State(s) => self.node.push_state(v, *s)?,
            Input::Reference(r) => self.node.push_reference(v, *r)?,
            _ => return Ok(()),
        }
        while let Some(c) = self.node.next_output(v)? {
            put(out, v, OutputTopic::Command, &c.header, as_bytes(&c));
        }
        Ok(())
    }
}
