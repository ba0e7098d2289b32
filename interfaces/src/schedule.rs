//! The lockstep schedule: which role is due at which frame. Every process computes the
//! same `due(frame)` from the scenario, so nobody needs to be told.

use crate::scenario::Scenario;

/// Frame periods of every periodic role of a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Schedule {
    /// Frame length [ns].
    pub dt_ns: u64,
    /// Last frame of the run.
    pub final_frame: u64,
    /// State publication period [frames].
    pub state_period: u64,
    /// Planner period [frames].
    pub planning_period: u64,
    /// Controller period [frames].
    pub control_period: u64,
    /// Camera period per vehicle [frames].
    pub camera_periods: Vec<u64>,
    /// Lag bound of lagging participants and the recorder [frames].
    pub max_lag: u64,
}

impl Schedule {
    pub fn new(s: &Scenario) -> Self {
        Schedule {
            dt_ns: s.dt_ns(),
            final_frame: s.final_frame(),
            state_period: s.period_frames(s.rates.state_hz),
            planning_period: s.period_frames(s.rates.planning_hz),
            control_period: s.period_frames(s.rates.control_hz),
            camera_periods: (0..s.vehicles.len())
                .map(|v| s.period_frames(s.cloud_rate_hz(v)))
                .collect(),
            max_lag: s.lockstep.max_lag_frames,
        }
    }

    /// Whether a role of `period` frames is due at `frame`.
    pub fn due(period: u64, frame: u64) -> bool {
        frame.is_multiple_of(period.max(1))
    }

    /// The latest frame ≤ `frame` at which a role of `period` was due.
    pub fn last_due(period: u64, frame: u64) -> u64 {
        frame - frame % period.max(1)
    }

    /// Sim time of `frame` [ns].
    pub fn stamp_ns(&self, frame: u64) -> u64 {
        frame * self.dt_ns
    }

    /// Camera period of vehicle `v`.
    pub fn camera_period(&self, v: usize) -> u64 {
        self.camera_periods.get(v).copied().unwrap_or(1)
    }

    /// Period [frames] of a topic of `cadence` for vehicle `v`; `None` for topics with
    /// no schedule (sporadic, final) and for those on every clock frame.
    pub fn period_of(&self, cadence: crate::topics::Cadence, v: usize) -> Option<u64> {
        use crate::topics::Cadence as C;
        match cadence {
            C::State => Some(self.state_period),
            C::Camera => Some(self.camera_period(v)),
            C::Planning => Some(self.planning_period),
            C::Control => Some(self.control_period),
            C::ClockFrames | C::Sporadic | C::Final => None,
        }
    }

    /// Whether the sim publishes anything (clock, states, clouds) at `frame`.
    pub fn publishes_at(&self, frame: u64) -> bool {
        Self::due(self.state_period, frame)
            || self.camera_periods.iter().any(|p| Self::due(*p, frame))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_due_is_the_latest_multiple() {
        assert_eq!(Schedule::last_due(33, 0), 0);
        assert_eq!(Schedule::last_due(33, 32), 0);
        assert_eq!(Schedule::last_due(33, 33), 33);
        assert_eq!(Schedule::last_due(33, 70), 66);
        assert_eq!(Schedule::last_due(10, 70), 70);
        assert!(Schedule::due(10, 70) && !Schedule::due(33, 70));
    }
}

/// Inputs of a periodic role, kept in arrival (= frame) order, so that the step of
/// frame k always uses the input of the last due frame ≤ k — whatever else has already
/// arrived — and a re-run is bit-for-bit the same.
#[derive(Debug, Clone)]
pub struct InputQueue<T> {
    items: std::collections::VecDeque<(u64, T)>,
}

impl<T: Clone> Default for InputQueue<T> {
    fn default() -> Self {
        Self {
            items: std::collections::VecDeque::new(),
        }
    }
}

impl<T: Clone> InputQueue<T> {
    /// Adds the input of `frame` (frames arrive in order).
    pub fn push(&mut self, frame: u64, item: T) {
        self.items.push_back((frame, item));
    }

    /// The input of frame `last_due(period, k)` if it has arrived; older inputs are
    /// dropped. `None` means: not yet — wait.
    pub fn for_frame(&mut self, period: u64, k: u64) -> Option<T> {
        let need = Schedule::last_due(period, k);
        while self.items.len() > 1 && self.items[1].0 <= need {
            self.items.pop_front();
        }
        match self.items.front() {
            Some((f, item)) if *f == need => Some(item.clone()),
            _ => None,
        }
    }

    /// The latest input with frame ≤ `k`, if any (older ones are dropped).
    pub fn latest_until(&mut self, k: u64) -> Option<T> {
        while self.items.len() > 1 && self.items[1].0 <= k {
            self.items.pop_front();
        }
        match self.items.front() {
            Some((f, item)) if *f <= k => Some(item.clone()),
            _ => None,
        }
    }
}

#[cfg(test)]
mod queue_tests {
    use super::*;

    #[test]
    fn picks_the_last_due_input_even_if_newer_ones_arrived() {
        let mut q = InputQueue::default();
        q.push(0, "p0");
        q.push(33, "p33");
        assert_eq!(q.for_frame(33, 30), Some("p0"));
        assert_eq!(q.for_frame(33, 40), Some("p33"));
        assert_eq!(q.for_frame(33, 70), None, "p66 has not arrived");
        q.push(66, "p66");
        assert_eq!(q.for_frame(33, 70), Some("p66"));
        assert_eq!(q.latest_until(80), Some("p66"));
    }
}

/// Joins a periodic role's trigger (the state of a due frame k) with the input it
/// needs for k (the message of the input's last due frame ≤ k), in frame order: the
/// pure core of every periodic service's step loop.
#[derive(Debug, Clone)]
pub struct StepJoin<T, I> {
    period: u64,
    input_period: u64,
    triggers: std::collections::VecDeque<(u64, T)>,
    inputs: InputQueue<I>,
}

impl<T: Clone, I: Clone> StepJoin<T, I> {
    /// A role running every `period` frames whose input is due every `input_period`.
    pub fn new(period: u64, input_period: u64) -> Self {
        StepJoin {
            period,
            input_period,
            triggers: std::collections::VecDeque::new(),
            inputs: InputQueue::default(),
        }
    }

    /// A trigger message of `frame`; kept only when the role is due at `frame`.
    pub fn push_trigger(&mut self, frame: u64, trigger: T) {
        if Schedule::due(self.period, frame) {
            self.triggers.push_back((frame, trigger));
        }
    }

    /// An input message of `frame`.
    pub fn push_input(&mut self, frame: u64, input: I) {
        self.inputs.push(frame, input);
    }

    /// The next step that can run — `(k, trigger of k, input for k)` — or `None` while
    /// the oldest pending step still waits for its input.
    pub fn next_step(&mut self) -> Option<(u64, T, I)> {
        let (k, _) = self.triggers.front()?;
        let input = self.inputs.for_frame(self.input_period, *k)?;
        let (k, trigger) = self.triggers.pop_front()?;
        Some((k, trigger, input))
    }
}

/// A vehicle index outside the scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("vehicle {vehicle} is not in the scenario ({vehicles} vehicle(s))")]
pub struct UnknownVehicle {
    /// The index given.
    pub vehicle: usize,
    /// Vehicles in the scenario.
    pub vehicles: usize,
}

/// One [`StepJoin`] per vehicle, addressed by a checked vehicle index: the pairing
/// every per-vehicle service node does (trigger state + input of its last due frame).
#[derive(Debug, Clone)]
pub struct VehicleJoins<T, I> {
    joins: Vec<StepJoin<T, I>>,
}

impl<T: Clone, I: Clone> VehicleJoins<T, I> {
    /// Vehicle `v`'s join is `join(v)`, for `vehicles` vehicles.
    pub fn new(vehicles: usize, join: impl FnMut(usize) -> StepJoin<T, I>) -> Self {
        VehicleJoins {
            joins: (0..vehicles).map(join).collect(),
        }
    }

    /// Number of vehicles.
    pub fn len(&self) -> usize {
        self.joins.len()
    }

    pub fn is_empty(&self) -> bool {
        self.joins.is_empty()
    }

    fn get(&mut self, v: usize) -> Result<&mut StepJoin<T, I>, UnknownVehicle> {
        let vehicles = self.joins.len();
        self.joins.get_mut(v).ok_or(UnknownVehicle {
            vehicle: v,
            vehicles,
        })
    }

    /// The trigger (state) of vehicle `v` at `frame` (frames in order).
    pub fn push_trigger(&mut self, v: usize, frame: u64, item: T) -> Result<(), UnknownVehicle> {
        self.get(v)?.push_trigger(frame, item);
        Ok(())
    }

    /// An input of vehicle `v` at `frame` (frames in order).
    pub fn push_input(&mut self, v: usize, frame: u64, item: I) -> Result<(), UnknownVehicle> {
        self.get(v)?.push_input(frame, item);
        Ok(())
    }

    /// Vehicle `v`'s next due step `(frame, trigger, input)`, once its input is there.
    pub fn next_step(&mut self, v: usize) -> Result<Option<(u64, T, I)>, UnknownVehicle> {
        Ok(self.get(v)?.next_step())
    }
}

#[cfg(test)]
mod join_tests {
    use super::*;

    #[test]
    fn steps_run_in_order_once_their_input_is_there() {
        let mut j = StepJoin::new(10, 33);
        for f in [0, 5, 10, 20, 30, 40] {
            j.push_trigger(f, f);
        }
        assert_eq!(j.next_step(), None, "no input yet");
        j.push_input(0, "p0");
        assert_eq!(j.next_step(), Some((0, 0, "p0")));
        assert_eq!(j.next_step(), Some((10, 10, "p0")), "frame 5 is not due");
        assert_eq!(j.next_step(), Some((20, 20, "p0")));
        assert_eq!(j.next_step(), Some((30, 30, "p0")));
        assert_eq!(j.next_step(), None, "frame 40 needs p33");
        j.push_input(33, "p33");
        j.push_input(66, "p66");
        assert_eq!(
            j.next_step(),
            Some((40, 40, "p33")),
            "p66 arrived early but 40 uses p33"
        );
        assert_eq!(j.next_step(), None);
    }
}
