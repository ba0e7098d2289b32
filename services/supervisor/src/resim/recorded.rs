//! What a recording holds for one resim, read through
//! [`RecordingFile`](crate::recording::RecordingFile): the service's inputs in playing
//! order (log time, then the causal order of the topic table within a frame) and its
//! recorded outputs by (vehicle, topic, frame). Each channel that feeds or carries
//! something is checked once, at its first message, against this build's table row
//! (type name, then layout hash) and against the scenario's vehicles.

use std::collections::btree_map::Entry;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use aviary_interfaces::msgs::{event_kind, Event, Header, Stamped};
use aviary_interfaces::schema::Schema;
use aviary_interfaces::topics::TopicKind;
use aviary_interfaces::zero_copy::{as_bytes, PlainOldDataWithoutPadding};
use aviary_planning::node::EVENT_SOURCE;

use super::inputs::{vehicle_channel, Input, InputTopic, OutputTopic};
use super::wiring::{ChannelRole, Wiring};
use super::{ResimError, ResimService};
use crate::recording::{
    frame_order, ChannelCheckError, ChannelMessage, RecordingFile, RecordingOpenError,
};

/// One output (recorded or produced): its stamp and raw struct bytes.
#[derive(Debug, Clone)]
pub(super) struct Output {
    /// Sim time of its frame [ns].
    pub stamp_ns: u64,
    pub bytes: Vec<u8>,
}

/// (vehicle, topic, frame).
pub(super) type OutputKey = (u32, OutputTopic, u64);

/// What the recording holds for this resim.
#[derive(Debug)]
pub(super) struct Recorded {
    /// `(log time [ns], vehicle, input)`, in playing order.
    pub inputs: Vec<(u64, usize, Input)>,
    /// The first recorded output of each (vehicle, topic, frame).
    pub outputs: BTreeMap<OutputKey, Output>,
    /// Outputs recorded again for a frame that already had one.
    pub duplicates: BTreeMap<(u32, OutputTopic), u64>,
}

/// Opens the recording, its errors worded as a resim's.
pub(super) fn open(path: &Path) -> Result<RecordingFile, ResimError> {
    RecordingFile::open(path).map_err(|e| match e {
        RecordingOpenError::Read { path, source } => ResimError::Read { path, source },
        RecordingOpenError::Mcap { path, source } => ResimError::Mcap { path, source },
        RecordingOpenError::NoMetadata { path } => ResimError::NoScenario { path },
    })
}

/// Reads the inputs and outputs of `wiring` (a resim of `service`) for a scenario of
/// `vehicles` vehicles; every vehicle must have recorded states.
pub(super) fn read_recorded(
    file: &RecordingFile,
    service: ResimService,
    wiring: &Wiring,
    vehicles: usize,
) -> Result<Recorded, ResimError> {
    let path = file.path.as_path();
    let mcap_err = |source| ResimError::Mcap {
        path: path.to_path_buf(),
        source,
    };
    let mut rec = Recorded {
        inputs: Vec::new(),
        outputs: BTreeMap::new(),
        duplicates: BTreeMap::new(),
    };
    let mut input_counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut checked = BTreeSet::new();
    for m in file.messages().map_err(mcap_err)? {
        let m = m.map_err(mcap_err)?;
        let ch = &*m.channel;
        let (Some(spec), Some(v)) = (ch.spec, ch.vehicle) else {
            continue;
        };
        let role = wiring.role_of(spec);
        if role == ChannelRole::Ignored {
            continue;
        }
        if checked.insert(ch.id) {
            ch.check().map_err(|e| channel_error(path, e))?;
            if v as usize >= vehicles {
                return Err(ResimError::NoSuchVehicle {
                    path: path.to_path_buf(),
                    channel: ch.name.clone(),
                    vehicle: v as usize,
                    vehicles,
                });
            }
        }
        let topic = match role {
            ChannelRole::Ignored => continue,
            ChannelRole::Input(topic) => {
                let input = match topic {
                    InputTopic::State => Input::State(decode(path, &m)?),
                    InputTopic::Perception => Input::Perception(decode(path, &m)?),
                    InputTopic::Obstacles => Input::Obstacles(Box::new(decode(path, &m)?)),
                    InputTopic::Reference => Input::Reference(decode(path, &m)?),
                };
                rec.inputs.push((m.log_time, v as usize, input));
                *input_counts.entry(ch.name.clone()).or_default() += 1;
                continue;
            }
            ChannelRole::Output(topic) => topic,
            ChannelRole::PlanningEvents => match planning_event(&decode(path, &m)?) {
                Some(topic) => topic,
                None => continue,
            },
        };
        let Some((header, bytes)) = stamped(path, &m, spec.kind)? else {
            continue;
        };
        match rec.outputs.entry((v, topic, header.frame)) {
            Entry::Vacant(e) => {
                e.insert(Output {
                    stamp_ns: header.stamp_ns,
                    bytes,
                });
            }
            Entry::Occupied(_) => *rec.duplicates.entry((v, topic)).or_default() += 1,
        }
    }
    // Log-time order; within a frame the causal order; the sort is stable.
    rec.inputs
        .sort_by_key(|(t, v, input)| (*t, frame_order(input.kind()), *v));
    for v in 0..vehicles as u32 {
        let channel = vehicle_channel(TopicKind::State, v);
        if !input_counts.contains_key(&channel) {
            return Err(ResimError::NoInputs {
                path: path.to_path_buf(),
                channel,
                service,
            });
        }
    }
    Ok(rec)
}

/// What a planning event is compared as: its mode switches and faults (other events
/// on the channel are the sim's).
fn planning_event(e: &Event) -> Option<OutputTopic> {
    if e.source_str() != EVENT_SOURCE {
        return None;
    }
    match e.kind {
        event_kind::MODE_SWITCH => Some(OutputTopic::ModeSwitch),
        event_kind::FAULT => Some(OutputTopic::Fault),
        _ => None,
    }
}

/// A message of a fixed-size topic of `kind`: its header and raw struct bytes;
/// `None` for the slice (cloud) topic.
fn stamped(
    path: &Path,
    m: &ChannelMessage<'_>,
    kind: TopicKind,
) -> Result<Option<(Header, Vec<u8>)>, ResimError> {
    aviary_interfaces::with_message_type!(kind, T => {
        let msg: T = decode(path, m)?;
        Ok(Some((*msg.header(), as_bytes(&msg).to_vec())))
    }, slice _E, _H => Ok(None))
}

fn decode<T: PlainOldDataWithoutPadding + Schema>(
    path: &Path,
    m: &ChannelMessage<'_>,
) -> Result<T, ResimError> {
    m.decode::<T>().map_err(|e| ResimError::Decode {
        path: path.to_path_buf(),
        channel: e.channel,
        type_name: e.type_name,
        len: e.len,
    })
}

/// A channel check failure, worded as a resim's.
pub(super) fn channel_error(path: &Path, e: ChannelCheckError) -> ResimError {
    let path = path.to_path_buf();
    match e {
        ChannelCheckError::NoMetadata { channel, key } => {
            ResimError::NoChannelMetadata { path, channel, key }
        }
        ChannelCheckError::Type {
            channel,
            recorded,
            expected,
        } => ResimError::TypeMismatch {
            path,
            channel,
            recorded,
            expected,
        },
        ChannelCheckError::Layout {
            channel,
            type_name,
            recorded,
            current,
        } => ResimError::LayoutMismatch {
            path,
            channel,
            type_name,
            recorded,
            current,
        },
    }
}
