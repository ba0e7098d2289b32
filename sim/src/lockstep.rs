//! The sim side of the lockstep protocol, as pure bookkeeping: which outputs of which
//! participant are due before frame k may be integrated, and — when they are late —
//! which process to blame (the first one in chain order whose output is missing).

use aviary_interfaces::roles::Role;
use aviary_interfaces::schedule::Schedule;
use aviary_interfaces::topics::{TopicKind, TopicSpec, VehicleSetup, TABLE};

/// A lockstep participant: a built-in role or a custom `[[process]]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Who {
    Role(Role),
    Process(String),
    /// Process `index` of a role run as a group (consensus), hosting agents
    /// `[first, first + count)`.
    Group {
        role: Role,
        index: usize,
        first: u32,
        count: u32,
    },
}

impl Who {
    /// Name used as the fault event's source.
    pub fn name(&self) -> &str {
        match self {
            Who::Role(r) | Who::Group { role: r, .. } => r.name(),
            Who::Process(n) => n,
        }
    }
}

impl std::fmt::Display for Who {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Who::Role(r) => write!(f, "{r}"),
            Who::Process(n) => write!(f, "process `{n}`"),
            Who::Group {
                role,
                index,
                first,
                count,
            } => write!(
                f,
                "{role} process {index} (agents {first}–{})",
                first + count.saturating_sub(1)
            ),
        }
    }
}

/// One lockstep output of the topic table (`lockstep_output` rows: perception, then
/// what each vehicle model is commanded through: reference and command of a
/// quadrotor, steering of a `nonholonomic3d`, …): the latest frame seen per vehicle,
/// who publishes it, and for which vehicles the row exists.
#[derive(Debug, Clone)]
pub struct Output {
    pub spec: &'static TopicSpec,
    /// Whether the row exists for each vehicle (`TopicSpec::applies`).
    pub applies: Vec<bool>,
    /// Latest frame received per vehicle.
    pub latest: Vec<Option<u64>>,
    /// Who publishes it per vehicle (a custom process granted the topic, or the
    /// table's built-in role).
    pub owners: Vec<Who>,
}

/// Latest output frame seen from every participant, per vehicle.
#[derive(Debug, Clone)]
pub struct Progress {
    /// The lockstep outputs, in chain order (the topic table's order).
    pub outputs: Vec<Output>,
    /// Latest clock frame the recorder acknowledged.
    pub recorder: Option<u64>,
    /// Latest clock frame each custom lockstep participant acknowledged.
    pub participants: Vec<Option<u64>>,
    participant_names: Vec<String>,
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
    /// Bookkeeping for `vehicles` chapter-5 quadrotors served by the built-in roles
    /// (what the tests use); [`Progress::for_setups`] in general.
    pub fn new(vehicles: usize) -> Self {
        let quadrotor = VehicleSetup {
            model: aviary_interfaces::vehicles::QUADROTOR.into(),
            sensing: aviary_interfaces::scenario::DEFAULT_SENSING.into(),
            strategy: "reactive_ch5".into(),
            swarm: false,
        };
        Self::for_setups(&vec![quadrotor; vehicles])
    }

    /// Bookkeeping for vehicles of these setups served by the built-in roles only:
    /// one [`Output`] per `lockstep_output` row of the topic table that exists for
    /// at least one of them.
    pub fn for_setups(setups: &[VehicleSetup]) -> Self {
        let vehicles = setups.len();
        let outputs = TABLE
            .iter()
            .filter(|s| s.lockstep_output)
            .map(|spec| Output {
                spec,
                applies: setups.iter().map(|v| spec.applies.holds(v)).collect(),
                latest: vec![None; vehicles],
                owners: vec![spec.role().map_or(Who::Process(String::new()), Who::Role); vehicles],
            })
            .filter(|o| o.applies.iter().any(|a| *a))
            .collect();
        Progress {
            outputs,
            recorder: None,
            participants: Vec::new(),
            participant_names: Vec::new(),
        }
    }

    /// Whether the last link of vehicle `v`'s chain (the command its model consumes)
    /// is due at frame `k`: then the sim waits for the whole chain of `v`.
    fn chain_due(&self, s: &Schedule, v: usize, k: u64) -> bool {
        self.outputs
            .iter()
            .rev()
            .find(|o| o.applies.get(v).copied().unwrap_or(false))
            .and_then(|o| s.period_of(o.spec.cadence, v))
            .is_some_and(|p| Schedule::due(p, k))
    }

    /// Whether frame `k` is a lockstep frame: some vehicle's command is due.
    pub fn lockstep_frame(&self, s: &Schedule, k: u64) -> bool {
        let n = self.outputs.first().map_or(0, |o| o.applies.len());
        (0..n).any(|v| self.chain_due(s, v, k))
    }

    /// The output of topic `kind`, if it is a lockstep output.
    pub fn output_mut(&mut self, kind: TopicKind) -> Option<&mut Output> {
        self.outputs.iter_mut().find(|o| o.spec.kind == kind)
    }

    /// Records that vehicle `v`'s output of `kind` for `frame` arrived.
    pub fn observe(&mut self, kind: TopicKind, v: usize, frame: u64) {
        if let Some(slot) = self.output_mut(kind).and_then(|o| o.latest.get_mut(v)) {
            *slot = Some(frame);
        }
    }

    /// Vehicle `v`'s output of `kind` is published by `who`.
    pub fn set_owner(&mut self, kind: TopicKind, v: usize, who: Who) {
        if let Some(slot) = self.output_mut(kind).and_then(|o| o.owners.get_mut(v)) {
            *slot = who;
        }
    }

    /// Adds custom lockstep participants (acknowledging clock frames).
    pub fn with_participants(mut self, names: &[String]) -> Self {
        self.participants = vec![None; names.len()];
        self.participant_names = names.to_vec();
        self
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
    /// - per vehicle whose command (the last output of its chain) is due at k: that
    ///   command of frame k (lag 0), and the outputs it depends on (for a quadrotor the
    ///   reference of the last planning frame ≤ k, for all the perception of the last
    ///   camera frame ≤ k) — checked in chain order to blame the right process;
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
        // Per vehicle, a frame where the last link of its chain (the command the sim
        // consumes) is due: everything it depends on must be there.
        let n = self.outputs.first().map_or(0, |o| o.applies.len());
        let due: Vec<bool> = (0..n)
            .map(|v| final_catch_up || self.chain_due(s, v, k))
            .collect();
        if due.iter().any(|d| *d) {
            // At the final frame nothing is published, so the last due frames are < k.
            let at = if final_catch_up {
                k.saturating_sub(1)
            } else {
                k
            };
            for out in &self.outputs {
                for (v, latest) in out.latest.iter().enumerate() {
                    if !(due[v] && out.applies[v]) {
                        continue;
                    }
                    let Some(period) = s.period_of(out.spec.cadence, v) else {
                        continue;
                    };
                    let need = Schedule::last_due(period, at);
                    if Self::behind(*latest, need) {
                        return Some(Missing {
                            role: out.owners[v].clone(),
                            vehicle: Some(v),
                            frame: need,
                            what: out.spec.kind.name(),
                        });
                    }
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
        p.observe(TopicKind::Perception, 0, 66);
        let m = p.missing(&s, 70, None, false).expect("planning due");
        assert_eq!((m.role, m.frame), (Who::Role(Role::Planning), 70));
        p.observe(TopicKind::Reference, 0, 70);
        assert_eq!(
            p.missing(&s, 70, None, false).map(|m| m.role),
            Some(Who::Role(Role::Control))
        );
        p.observe(TopicKind::Command, 0, 70);
        assert_eq!(p.missing(&s, 70, None, false), None);
        // An older perception is not enough.
        p.observe(TopicKind::Perception, 0, 33);
        assert_eq!(
            p.missing(&s, 70, None, false).map(|m| m.role),
            Some(Who::Role(Role::Sensing))
        );
    }

    #[test]
    fn final_catch_up_needs_the_last_outputs() {
        let s = schedule();
        let mut p = Progress::new(1);
        p.observe(TopicKind::Perception, 0, 99);
        p.observe(TopicKind::Reference, 0, 100);
        p.observe(TopicKind::Command, 0, 100);
        // Final frame 101: last camera frame 99, last planning/control frame 100.
        assert_eq!(p.missing(&s, 101, None, true), None);
        p.observe(TopicKind::Perception, 0, 66);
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
        p.set_owner(TopicKind::Command, 0, Who::Process("my-controller".into()));
        p.observe(TopicKind::Perception, 0, 66);
        p.observe(TopicKind::Reference, 0, 70);
        assert_eq!(
            p.missing(&s, 70, None, false).map(|m| m.role),
            Some(Who::Process("my-controller".into()))
        );
    }

    #[test]
    fn a_kinematic_vehicle_waits_for_its_perception_and_steering_only() {
        let s = Schedule {
            camera_periods: vec![33, 33],
            ..schedule()
        };
        let setups = [
            VehicleSetup {
                model: "quadrotor".into(),
                sensing: "nearest_obstacle".into(),
                strategy: "reactive_ch5".into(),
                swarm: false,
            },
            VehicleSetup {
                model: "nonholonomic3d".into(),
                sensing: "ellipsoids".into(),
                strategy: "reactive_ch4".into(),
                swarm: false,
            },
        ];
        let mut p = Progress::for_setups(&setups);
        let kinds: Vec<_> = p.outputs.iter().map(|o| o.spec.kind).collect();
        assert_eq!(
            kinds,
            [
                TopicKind::Perception,
                TopicKind::Reference,
                TopicKind::Command,
                TopicKind::Steering
            ]
        );
        assert!(p.lockstep_frame(&s, 70) && !p.lockstep_frame(&s, 71));
        for k in [TopicKind::Reference, TopicKind::Command] {
            p.observe(k, 0, 70);
        }
        p.observe(TopicKind::Perception, 0, 66);
        // Vehicle 1: perception, then steering (no reference, no command).
        let m = p.missing(&s, 70, None, false).expect("vehicle 1 due");
        assert_eq!((m.vehicle, m.what), (Some(1), "perception"));
        p.observe(TopicKind::Perception, 1, 66);
        let m = p.missing(&s, 70, None, false).expect("steering due");
        assert_eq!((m.role, m.what), (Who::Role(Role::Planning), "steering"));
        p.observe(TopicKind::Steering, 1, 70);
        assert_eq!(p.missing(&s, 70, None, false), None);
    }
}
