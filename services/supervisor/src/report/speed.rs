//! Speed ‖v‖ and angular speed ‖Ω‖ over time, with the strategy's `V̄` and turn-rate
//! bound (`Ω_max` of ch. 5, `ū` of ch. 4) as horizontal lines.

use super::data::RunData;
use super::plot::{palette, Panel, Plot, BOUND};
use super::{thin, Figure};

/// The speed figure.
pub struct Speed;

impl Figure for Speed {
    fn name(&self) -> &'static str {
        "speed"
    }

    fn caption(&self) -> &'static str {
        "Top: speed ‖v‖ of every vehicle, dashed V̄ (the strategy's cruise speed). Bottom: \
         ‖Ω‖, the norm of the body angular velocity, dashed the strategy's bound (Ω_max in \
         ch. 5; ū, the bound on the heading's turn rate, in ch. 4)."
    }

    fn build(&self, run: &RunData) -> Option<Plot> {
        if run.is_swarm() {
            return None;
        }
        let th = &run.thresholds;
        let mut v_panel = Panel::new("Speed", "t [s]", "‖v‖ [m/s]");
        let mut w_panel = Panel::new("Angular speed", "t [s]", "‖Ω‖ [rad/s]");
        for (i, v) in run.vehicles.iter().enumerate() {
            let speed = v.states.iter().map(|s| (s.t, s.speed)).collect();
            v_panel.line(
                format!("v{i}/speed"),
                v.name.clone(),
                palette(i),
                thin(speed),
            );
            let omega = v.states.iter().map(|s| (s.t, s.omega)).collect();
            w_panel.line(
                format!("v{i}/omega"),
                v.name.clone(),
                palette(i),
                thin(omega),
            );
        }
        v_panel.hline("v_bar", "V̄", BOUND, th.v_bar);
        if let Some((bound, name)) = th.rate_bound {
            w_panel.hline("rate_bound", name, BOUND, Some(bound));
        }
        Some(Plot {
            title: format!("Speed and angular speed — {}", run.scenario.name),
            rows: 2,
            cols: 1,
            panels: vec![v_panel, w_panel],
        })
    }
}
