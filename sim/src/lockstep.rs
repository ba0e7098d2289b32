//! The sim side of the lockstep protocol, as pure bookkeeping: which outputs of which
//! participant are due before frame k may be integrated, and — when they are late —
//! which process to blame (the first one in chain order whose output is missing).

use aviary_interfaces::roles::Role;
use aviary_interfaces::schedule::Schedule;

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
}

/// A participant's output that is due but missing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Missing {
    pub role: Role,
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
    pub fn new(vehicles: usize) -> Self {
        Progress {
            perception: vec![None; vehicles],
            reference: vec![None; vehicles],
            command: vec![None; vehicles],
            recorder: None,
        }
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
    /// - recorder: the last clock published at or before `k − max_lag` (bounded lag);
    ///   `recorder_need` is that frame, computed by the caller from what it published.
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
                        role: Role::Sensing,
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
                        role: Role::Planning,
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
                        role: Role::Control,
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
                    role: Role::Recorder,
                    vehicle: None,
                    frame: need,
                    what: "recorder acknowledgement",
                });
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
        assert_eq!(m.role, Role::Recorder);
    }

    #[test]
    fn blames_the_first_missing_in_chain_order() {
        let s = schedule();
        let mut p = Progress::new(1);
        // Frame 70: perception of 66, reference of 70, command of 70 are due.
        assert_eq!(
            p.missing(&s, 70, None, false).map(|m| m.role),
            Some(Role::Sensing)
        );
        p.perception[0] = Some(66);
        let m = p.missing(&s, 70, None, false).expect("planning due");
        assert_eq!((m.role, m.frame), (Role::Planning, 70));
        p.reference[0] = Some(70);
        assert_eq!(
            p.missing(&s, 70, None, false).map(|m| m.role),
            Some(Role::Control)
        );
        p.command[0] = Some(70);
        assert_eq!(p.missing(&s, 70, None, false), None);
        // An older perception is not enough.
        p.perception[0] = Some(33);
        assert_eq!(
            p.missing(&s, 70, None, false).map(|m| m.role),
            Some(Role::Sensing)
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
}
