//! When the run ends: at the scenario's last frame, or once every vehicle has reached
//! its goal and the settle time has passed since the last of them did.

/// The end-of-run rule and the goal frames it depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunEnd {
    /// Last frame of the run (the schedule's `final_frame`).
    pub final_frame: u64,
    /// Frames to keep simulating after the last vehicle reached its goal [frames].
    pub settle_frames: u64,
    /// Frame at which a vehicle last reached its goal.
    pub last_goal_frame: Option<u64>,
}

impl RunEnd {
    /// No goal reached yet.
    pub fn new(final_frame: u64, settle_frames: u64) -> Self {
        RunEnd {
            final_frame,
            settle_frames,
            last_goal_frame: None,
        }
    }

    /// Settle frames of `settle_s` [s] at `physics_hz` [Hz] (rounded to a frame).
    pub fn settle_frames(settle_s: f64, physics_hz: f64) -> u64 {
        (settle_s * physics_hz).round() as u64
    }

    /// A vehicle reached its goal at `frame`.
    pub fn goal_reached(&mut self, frame: u64) {
        self.last_goal_frame = Some(frame);
    }

    /// Frame `frame` is the final one: the last frame of the schedule, or every vehicle
    /// is at its goal (`all_at_goal`) and the settle time since the last goal is over.
    pub fn is_final(&self, frame: u64, all_at_goal: bool) -> bool {
        let settled = all_at_goal
            && self
                .last_goal_frame
                .is_some_and(|g| frame >= g + self.settle_frames);
        frame >= self.final_frame || settled
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schedule_ends_the_run_whatever_the_goals() {
        let end = RunEnd::new(1_000, 50);
        assert!(!end.is_final(999, false));
        assert!(end.is_final(1_000, false));
        assert!(end.is_final(1_000, true));
    }

    #[test]
    fn all_goals_end_the_run_after_the_settle_time_of_the_last() {
        let mut end = RunEnd::new(1_000, 50);
        end.goal_reached(100);
        end.goal_reached(300);
        assert!(
            !end.is_final(349, true),
            "still settling after the last goal"
        );
        assert!(end.is_final(350, true));
        assert!(!end.is_final(350, false), "a vehicle is not at its goal");
    }

    #[test]
    fn no_goal_reached_never_settles() {
        let end = RunEnd::new(1_000, 0);
        assert!(!end.is_final(10, true), "no vehicles reached anything");
    }

    #[test]
    fn settle_time_rounds_to_frames() {
        assert_eq!(RunEnd::settle_frames(0.5, 1000.0), 500);
        assert_eq!(RunEnd::settle_frames(0.0004, 1000.0), 0);
        assert_eq!(RunEnd::settle_frames(0.0006, 1000.0), 1);
    }
}
