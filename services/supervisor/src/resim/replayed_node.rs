//! Running the service's pure node — `PlanningNode` or `ControlNode`, the same code the
//! service process runs — over the recorded inputs in playing order: each input is
//! pushed, then every output the node has ready for that vehicle is taken.

use std::collections::BTreeMap;

use aviary_control::node::ControlNode;
use aviary_interfaces::msgs::Header;
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::zero_copy::as_bytes;
use aviary_planning::node::{PlanningNode, PlanningStepError};

use super::inputs::{Input, OutputTopic};
use super::recorded::{Output, OutputKey};
use super::{ResimError, ResimService};

/// Feeds `inputs` (`(log time, vehicle, input)`, in playing order) to the node of
/// `service` built from `scenario`; every output it produces, by (vehicle, topic,
/// frame).
pub(super) fn run_node(
    scenario: &Scenario,
    service: ResimService,
    inputs: &[(u64, usize, Input)],
) -> Result<BTreeMap<OutputKey, Output>, ResimError> {
    let mut out = BTreeMap::new();
    let mut put = |v: usize, t: OutputTopic, h: Header, b: &[u8]| {
        out.insert(
            (v as u32, t, h.frame),
            Output {
                stamp_ns: h.stamp_ns,
                bytes: b.to_vec(),
            },
        );
    };
    match service {
        ResimService::Planning => {
            let mut node = PlanningNode::new(scenario)?;
            for (_, v, input) in inputs {
                match input {
                    Input::State(s) => node.push_state(*v, *s).map_err(PlanningStepError::from)?,
                    Input::Perception(p) => node
                        .push_perception(*v, *p)
                        .map_err(PlanningStepError::from)?,
                    Input::Reference(_) => continue,
                }
                while let Some(o) = node.next_output(*v)? {
                    put(
                        *v,
                        OutputTopic::Reference,
                        o.reference.header,
                        as_bytes(&o.reference),
                    );
                    if let Some(e) = o.mode_switch {
                        put(*v, OutputTopic::ModeSwitch, e.header, as_bytes(&e));
                    }
                }
            }
        }
        ResimService::Control => {
            let mut node = ControlNode::new(scenario)?;
            for (_, v, input) in inputs {
                match input {
                    Input::State(s) => node.push_state(*v, *s)?,
                    Input::Reference(r) => node.push_reference(*v, *r)?,
                    Input::Perception(_) => continue,
                }
                while let Some(c) = node.next_output(*v)? {
                    put(*v, OutputTopic::Command, c.header, as_bytes(&c));
                }
            }
        }
    }
    Ok(out)
}
