//! The planning process: the ch5 reactive trajectory generator for every vehicle. At
//! each planning frame k it takes the state of k and the perception of the last camera
//! frame ≤ k, steps the generator, and publishes p_r, v_r, a_r, ψ_r stamped k; mode
//! switches are published as events. Blocks on events; exits on the final clock.

use anyhow::{Context, Result};
use aviary_interfaces::bus::{exit_on_error, ProcessContext};
use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{
    event_kind, Event, Header, Perception, State, TrajectoryReference, MODE_OBSTACLE_AVOIDANCE,
    MODE_PURE_PURSUIT,
};
use aviary_interfaces::roles::Role;
use aviary_interfaces::scenario::StrategyConfig;
use aviary_interfaces::schedule::{Schedule, StepJoin};
use aviary_planning::{
    step, Ch5Params, Ch5State, Mode, ObstacleObservation, PlannerInput, YawMode,
};

fn main() {
    exit_on_error("aviary-planning", run());
}

fn mode_code(m: Mode) -> u32 {
    match m {
        Mode::ObstacleAvoidance => MODE_OBSTACLE_AVOIDANCE,
        _ => MODE_PURE_PURSUIT,
    }
}

fn run() -> Result<()> {
    let ctx = ProcessContext::start(Role::Planning).context("planning start-up")?;
    let t = &ctx.topics;
    let sc = &ctx.scenario;
    let schedule = Schedule::new(sc);
    let n = t.vehicles();
    let StrategyConfig::ReactiveCh5(cfg) = &sc.strategy;
    let params = Ch5Params {
        v_bar: cfg.v_bar,
        omega_max: cfg.omega_max,
        c_v: cfg.c_v,
        mu: cfg.mu,
        d0: cfg.d0,
        c: cfg.c,
        delta: cfg.delta,
        gamma: cfg.gamma,
        epsilon: cfg.epsilon,
        epsilon_bar: cfg.epsilon_bar,
        r1_tolerance: cfg.c_tolerance,
        avoidance_enabled: cfg.avoidance,
        yaw: match cfg.yaw_deg {
            Some(deg) => YawMode::Fixed(deg.to_radians()),
            None => YawMode::AlignWithHeading,
        },
        ..Ch5Params::default()
    };
    params.validate().context("strategy parameters")?;

    let clock = ctx.bus.subscriber(&t.clock())?;
    let states = (0..n)
        .map(|v| ctx.bus.subscriber(&t.state(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let perceptions = (0..n)
        .map(|v| ctx.bus.subscriber(&t.perception(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut refs = (0..n)
        .map(|v| ctx.bus.publisher(&t.reference(v)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut events = (0..n)
        .map(|v| ctx.bus.publisher(&t.vehicle_events(v)))
        .collect::<Result<Vec<_>, _>>()?;

    let goals: Vec<Vec3> = sc.vehicles.iter().map(|v| Vec3::from(v.goal)).collect();
    let mut planners: Vec<Option<Ch5State>> = vec![None; n as usize];
    let mut joins: Vec<StepJoin<State, Perception>> = (0..n as usize)
        .map(|v| StepJoin::new(schedule.planning_period, schedule.camera_period(v)))
        .collect();
    let dt = schedule.planning_period as f64 * sc.dt();

    let mut inputs: Vec<_> = states.iter().map(|s| s.listener()).collect();
    inputs.extend(perceptions.iter().map(|s| s.listener()));

    ctx.serve(&clock, inputs, || -> Result<()> {
        for v in 0..n as usize {
            states[v].drain(|s| joins[v].push_trigger(s.header.frame, s))?;
            perceptions[v].drain(|p| joins[v].push_input(p.header.frame, p))?;
            while let Some((k, s, p)) = joins[v].next_step() {
                let planner = match &mut planners[v] {
                    Some(pl) => pl,
                    slot => slot.insert(
                        Ch5State::new(s.position(), s.velocity(), goals[v], &params)
                            .map_err(|e| anyhow::anyhow!("vehicle {v}: planner init: {e}"))?,
                    ),
                };
                let obstacle = (p.obstacle_seen != 0).then(|| ObstacleObservation {
                    distance: p.distance,
                    distance_rate: p.distance_rate,
                    nearest_point: Vec3::from(p.nearest_point),
                    safe_direction: Vec3::from(p.safe_direction),
                });
                let out = step(
                    planner,
                    &params,
                    &PlannerInput {
                        goal: goals[v],
                        dt,
                        obstacle,
                    },
                );
                let stamp = s.header.stamp_ns;
                refs[v].publish(TrajectoryReference {
                    header: Header::new(v as u32, k, stamp, 0),
                    position: out.position.into(),
                    velocity: out.velocity.into(),
                    acceleration: out.acceleration.into(),
                    yaw: out.yaw,
                    yaw_rate: 0.0,
                    mode: mode_code(out.mode),
                    pad: 0,
                })?;
                if let Some(sw) = out.switch {
                    let text = format!(
                        "vehicle {v}: {:?} -> {:?} ({:?}) at d = {:.3} m",
                        sw.from, sw.to, sw.reason, out.distance
                    );
                    events[v].publish(Event::new(
                        Header::new(v as u32, k, stamp, 0),
                        event_kind::MODE_SWITCH,
                        mode_code(sw.to),
                        f64::from(mode_code(sw.from)),
                        "planning",
                        &text,
                    ))?;
                }
            }
        }
        Ok(())
    })
}
