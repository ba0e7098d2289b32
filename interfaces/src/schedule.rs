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
            camera_periods: s
                .vehicles
                .iter()
                .map(|v| s.period_frames(v.camera.rate_hz))
                .collect(),
            max_lag: s.lockstep.max_lag_frames,
        }
    }

    /// Whether a role of `period` frames is due at `frame`.
    pub fn due(period: u64, frame: u64) -> bool {
        frame % period.max(1) == 0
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
