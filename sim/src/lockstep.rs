//! The sim side of the lockstep protocol, as pure bookkeeping: which outputs of which
//! participant are due before frame k may be integrated, and — when they are late —
//! which process to blame (the first one in chain order whose output is missing).

use aviary_interfaces::roles::Role;
use aviary_interfaces::schedule::Schedule;

/// A lockstep participant: a built-in role or a custom `[[process]]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Who {
    Role(Role),
    Process(String),
}

impl Who {
    /// Name used as the fault event's source.
    pub fn name(&self) -> &str {
        match self {
            Who::Role(r) => r.name(),
            Who::Process(n) => n,
        }
    }
}

impl std::fmt::Display for Who {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Who::Role(r) => write!(f, "{r}"),
            Who::Process(n) => write!(f, "process `{n}`"),
        }
    }
}

/// Latest output frame seen from every participant, per vehicle.
#[derive(Debug, Clone)]
pub struct Progress {
    /// Latest perception frame per vehicle.
    pub perception: Vec<Option<u64>>,
    /// Latest reference frame per vehicle.
    pub reference: Vec<Option<u64>>,
    /// Latest command frame per vehicle.
    pub command: Vec<Option<u64>>,
    /// Latest clock frame the recorder acknowledged.
    pub recorder: Option<u64>,
    /// Latest clock frame each custom lockstep participant acknowledged.
    pub participants: Vec<Option<u64>>,
    participant_names: Vec<String>,
    /// Who publishes each vehicle's perception, reference and command (a custom
    /// process granted the topic, or the built-in role).
    owners: [Vec<Who>; 3],
}

/// A participant's output that is due but missing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Missing {
    pub role: Who,
    pub vehicle: Option<usize>,
    /// The frame whose output is missing.
    pub frame: u64,
    pub what: &'static str,
}

impl std::fmt::Display for Missing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.vehicle {
            Some(v) => write!(f, "{} of vehicle {v} for frame {}", self.what, self.frame),
            None => write!(f, "{} for frame {}", self.what, self.frame),
        }
    }
}

impl Progress {
    /// Bookkeeping for `vehicles` vehicles served by the built-in roles only.
    pub fn new(vehicles: usize) -> Self {
        Progress {
            perception: vec![None; vehicles],
            reference: vec![None; vehicles],
            command: vec![None; vehicles],
            recorder: None,
            participants: Vec::new(),
            participant_names: Vec::new(),
            owners: [
                vec![Who::Role(Role::Sensing); vehicles],
                vec![Who::Role(Role::Planning); vehicles],
                vec![Who::Role(Role::Control); vehicles],
            ],
        }
    }

    /// Adds custom lockstep participants (acknowledging clock frames).
    pub fn with_participants(mut self, names: &[String]) -> Self {
        self.participants = vec![None; names.len()];
        self.participant_names = names.to_vec();
        self
    }

    /// Vehicle `v`'s perception (0), reference (1) or command (2) is published by `who`.
    pub fn set_owner(&mut self, output: usize, v: usize, who: Who) {
        if let Some(slot) = self.owners.get_mut(output).and_then(|o| o.get_mut(v)) {
            *slot = who;
        }
    }

    /// The oldest acknowledged clock frame over the recorder and every participant
    /// (`None` while any has acknowledged nothing).
    pub fn slowest_ack(&self) -> Option<u64> {
        let mut min = self.recorder?;
        for p in &self.participants {
            min = min.min((*p)?);
        }
        Some(min)
    }

    /// After the final clock: the recorder must acknowledge a complete file (frame
    /// `u64::MAX`) and every participant the final frame.
    pub fn final_ack_missing(&self, final_frame: u64) -> Option<Missing> {
        if self.recorder != Some(u64::MAX) {
            return Some(Missing {
                role: Who::Role(Role::Recorder),
                vehicle: None,
                frame: final_frame,
                what: "final acknowledgement",
            });
        }
        for (name, ack) in self.participant_names.iter().zip(&self.participants) {
            if Self::behind(*ack, final_frame) {
                return Some(Missing {
                    role: Who::Process(name.clone()),
                    vehicle: None,
                    frame: final_frame,
                    what: "final acknowledgement",
                });
            }
        }
        None
    }

    fn behind(have: Option<u64>, need: u64) -> bool {
        have.is_none_or(|h| h < need)
    }

    /// What must have arrived before the sim integrates frame `k` → `k + 1`, in chain
    /// order; `None` when everything due is there.
    ///
    /// - control: on a control frame, the command of frame k (lag 0);
    /// - planning / sensing: on a control frame, the outputs the command of k depends
    ///   on (reference of the last planning frame ≤ k, perception of the last camera
    ///   frame ≤ k) — checked to blame the right process;
    /// - recorder, then custom participants: the last clock published at or before
    ///   `k − max_lag` (bounded lag); `recorder_need` is that frame, computed by the
    ///   caller from what it published.
    ///
    /// With `final_catch_up`, every participant must have answered everything the sim
    /// published (lag 0 for all) — before the final clock is sent.
    pub fn missing(
        &self,
        s: &Schedule,
        k: u64,
        recorder_need: Option<u64>,
        final_catch_up: bool,
    ) -> Option<Missing> {
        let control_frame = Schedule::due(s.control_period, k);
        if control_frame || final_catch_up {
            // At the final frame nothing is published, so the last due frames are < k.
            let at = if final_catch_up {
                k.saturating_sub(1)
            } else {
                k
            };
            for v in 0..self.command.len() {
                let need = Schedule::last_due(s.camera_period(v), at);
                if Self::behind(self.perception[v], need) {
                    return Some(Missing {
                        role: self.owners[0][v].clone(),
                        vehicle: Some(v),
                        frame: need,
                        what: "perception",
                    });
                }
            }
            for v in 0..self.command.len() {
                let need = Schedule::last_due(s.planning_period, at);
                if Self::behind(self.reference[v], need) {
                    return Some(Missing {
                        role: self.owners[1][v].clone(),
                        vehicle: Some(v),
                        frame: need,
                        what: "reference",
                    });
                }
            }
            for v in 0..self.command.len() {
                let need = Schedule::last_due(s.control_period, at);
                if Self::behind(self.command[v], need) {
                    return Some(Missing {
                        role: self.owners[2][v].clone(),
                        vehicle: Some(v),
                        frame: need,
                        what: "command",
                    });
                }
            }
        }
        if let Some(need) = recorder_need {
            if Self::behind(self.recorder, need) {
                return Some(Missing {
                    role: Who::Role(Role::Recorder),
                    vehicle: None,
                    frame: need,
                    what: "recorder acknowledgement",
                });
            }
            for (name, ack) in self.participant_names.iter().zip(&self.participants) {
                if Self::behind(*ack, need) {
                    return Some(Missing {
                        role: Who::Process(name.clone()),
                        vehicle: None,
                        frame: need,
                        what: "acknowledgement",
                    });
                }
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schedule() -> Schedule {
        Schedule {
            dt_ns: 1_000_000,
            final_frame: 10_000,
            state_period: 10,
            planning_period: 10,
            control_period: 10,
            camera_periods: vec![33],
            max_lag: 100,
        }
    }

    #[test]
    fn nothing_due_between_control_frames_except_recorder() {
        let p = Progress::new(1);
        assert_eq!(p.missing(&schedule(), 5, None, false), None);
        let m = p
            .missing(&schedule(), 5, Some(0), false)
            .expect("recorder due");
        assert_eq!(m.role, Who::Role(Role::Recorder));
    }

    #[test]
    fn blames_the_first_missing_in_chain_order() {
        let s = schedule();
        let mut p = Progress::new(1);
        // Frame 70: perception of 66, reference of 70, command of 70 are due.
        assert_eq!(
            p.missing(&s, 70, None, false).map(|m| m.role),
            Some(Who::Role(Role::Sensing))
        );
        p.perception[0] = Some(66);
        let m = p.missing(&s, 70, None, false).expect("planning due");
        assert_eq!((m.role, m.frame), (Who::Role(Role::Planning), 70));
        p.reference[0] = Some(70);
        assert_eq!(
            p.missing(&s, 70, None, false).map(|m| m.role),
            Some(Who::Role(Role::Control))
        );
        p.command[0] = Some(70);
        assert_eq!(p.missing(&s, 70, None, false), None);
        // An older perception is not enough.
        p.perception[0] = Some(33);
        assert_eq!(
            p.missing(&s, 70, None, false).map(|m| m.role),
            Some(Who::Role(Role::Sensing))
        );
    }

    #[test]
    fn final_catch_up_needs_the_last_outputs() {
        let s = schedule();
        let mut p = Progress::new(1);
        p.perception[0] = Some(99);
        p.reference[0] = Some(100);
        p.command[0] = Some(100);
        // Final frame 101: last camera frame 99, last planning/control frame 100.
        assert_eq!(p.missing(&s, 101, None, true), None);
        p.perception[0] = Some(66);
        assert_eq!(p.missing(&s, 101, None, true).map(|m| m.frame), Some(99));
    }

    #[test]
    fn participants_bound_the_lag_and_are_blamed_by_name() {
        let s = schedule();
        let mut p = Progress::new(1).with_participants(&["geofence".to_string()]);
        p.recorder = Some(50);
        assert_eq!(
            p.slowest_ack(),
            None,
            "the participant acknowledged nothing"
        );
        let m = p.missing(&s, 5, Some(40), false).expect("participant due");
        assert_eq!(m.role, Who::Process("geofence".into()));
        p.participants[0] = Some(40);
        assert_eq!(p.slowest_ack(), Some(40));
        assert_eq!(p.missing(&s, 5, Some(40), false), None);
        // Final: recorder's complete-file ack, then the participant's final frame.
        assert_eq!(
            p.final_ack_missing(100).map(|m| m.role),
            Some(Who::Role(Role::Recorder))
        );
        p.recorder = Some(u64::MAX);
        assert_eq!(
            p.final_ack_missing(100).map(|m| m.role),
            Some(Who::Process("geofence".into()))
        );
        p.participants[0] = Some(100);
        assert_eq!(p.final_ack_missing(100), None);
    }

    #[test]
    fn a_handed_over_output_blames_its_owner() {
        let s = schedule();
        let mut p = Progress::new(1);
        p.set_owner(2, 0, Who::Process("my-controller".into()));
        p.perception[0] = Some(66);
        p.reference[0] = Some(70);
        assert_eq!(
            p.missing(&s, 70, None, false).map(|m| m.role),
            Some(Who::Process("my-controller".into()))
        );
    }
}
