//! Re-simulation against a real recording (`aviary_supervisor::resim`, what `aviary
//! resim` runs): the default scenario is recorded once; planning and control re-run on
//! its inputs reproduce every recorded output bit for bit, a perturbed V̄ diverges
//! exactly where the ch5 law says, and an unknown `--set` key is refused by name.

use aviary_interfaces::math::Vec3;
use aviary_interfaces::msgs::{event_kind, Event, State};
use aviary_interfaces::scenario::Scenario;
use aviary_interfaces::schedule::Schedule;
use aviary_planning::node::EVENT_SOURCE;
use aviary_planning::{desired_speed, goal_error, ReferenceState};
use aviary_supervisor::resim::{
    resim, DivergenceKind, FieldValue, OutputTopic, OverrideError, ResimArgs, ResimError,
    ResimReport, ResimService, SetOverride,
};

use crate::support::{
    assert_nothing_left, run, shipped_scenario, spawned_pids, Recording, Scratch,
};

const SCENARIO: &str = "default.toml";

fn resim_ok(args: &ResimArgs) -> ResimReport {
    resim(args).unwrap_or_else(|e| panic!("resim {:?} failed: {e}", args.service))
}

fn set(arg: &str) -> SetOverride {
    arg.parse()
        .unwrap_or_else(|e| panic!("`{arg}` should parse: {e}"))
}

#[test]
fn resim_reproduces_a_recording_and_finds_where_a_perturbation_diverges() {
    let scratch = Scratch::new("resim");
    let out = run(&shipped_scenario(SCENARIO), &scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "the default run must succeed\n{t}");
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);
    let rec = Recording::read(&scratch.record);
    let scenario = Scenario::from_file(shipped_scenario(SCENARIO)).expect("shipped scenario");

    planning_reproduces_the_recording(&scratch, &rec);
    control_reproduces_the_recording(&scratch, &rec);
    a_perturbed_v_bar_diverges_at_the_first_planning_frame(&scratch, &rec, &scenario);
    an_unknown_key_is_refused_by_name(&scratch);
}

/// (a) Planning, no override: every recorded reference and mode switch is reproduced.
fn planning_reproduces_the_recording(scratch: &Scratch, rec: &Recording) {
    let report = resim_ok(&ResimArgs::new(&scratch.record, ResimService::Planning));
    let text = report.to_string();
    assert!(report.identical(), "planning resim diverged:\n{text}");
    assert!(text.starts_with("no divergence: "), "{text}");
    assert!(report.outputs_compared() > 0, "{text}");

    let references = rec.count("/v0/reference") as u64;
    let switches = rec
        .decode::<Event>("/v0/events")
        .iter()
        .filter(|e| e.kind == event_kind::MODE_SWITCH && e.source_str() == EVENT_SOURCE)
        .count() as u64;
    assert!(switches > 0, "the default course switches to M2 and back");
    let stats = |t| report.topics.get(&(0, t)).copied().unwrap_or_default();
    assert_eq!(
        stats(OutputTopic::Reference).identical,
        references,
        "{text}"
    );
    assert_eq!(stats(OutputTopic::ModeSwitch).identical, switches, "{text}");
    assert_eq!(report.frames_compared, references, "{text}");
}

/// (c) Control, no override: every recorded command is reproduced.
fn control_reproduces_the_recording(scratch: &Scratch, rec: &Recording) {
    let report = resim_ok(&ResimArgs::new(&scratch.record, ResimService::Control));
    let text = report.to_string();
    assert!(report.identical(), "control resim diverged:\n{text}");
    let commands = rec.count("/v0/command") as u64;
    assert!(commands > 0);
    let stats = report
        .topics
        .get(&(0, OutputTopic::Command))
        .copied()
        .unwrap_or_default();
    assert_eq!(stats.identical, commands, "{text}");
}

/// (b) V̄ × 1.2. At the first planning frame k₀ the generator starts from the vehicle
/// (p_r = p, V = ‖v‖, s_r from v or the goal: no V̄), so p_r(k₀) and v_r(k₀) = V s_r are
/// unchanged; a_r(k₀) = c_v tanh(μ(V₀ − V)) s_r + V Ω with V₀ = V̄ tanh(μ‖p_e‖) (eq.
/// `equ:ch5:V0`) and Ω_PP independent of V̄, so a_r(k₀) moves by exactly
/// Δ(c_v tanh(μ(V₀ − V))) s_r. Nothing earlier exists: k₀ is the first divergent frame.
fn a_perturbed_v_bar_diverges_at_the_first_planning_frame(
    scratch: &Scratch,
    rec: &Recording,
    scenario: &Scenario,
) {
    let params = aviary_planning::strategies::ch5_params(scenario).expect("ch5 strategy");
    let perturbed = params.v_bar * 1.2;

    let schedule = Schedule::new(scenario);
    let first: State = rec
        .decode::<State>("/v0/state")
        .into_iter()
        .find(|s| Schedule::due(schedule.planning_period, s.header.frame))
        .expect("a state at a planning frame");
    let k0 = first.header.frame;
    let goal = Vec3::from(scenario.vehicles[0].goal);
    let r0 =
        ReferenceState::from_vehicle(first.position(), first.velocity(), goal, params.hover_speed);
    let p_e = goal_error(&goal, &r0.position);
    let rate = |v_bar| {
        params
            .reference_model()
            .speed_rate(desired_speed(v_bar, params.mu, &p_e), r0.speed)
    };
    let expected = r0.heading * (rate(perturbed) - rate(params.v_bar));
    assert!(
        expected.norm() > 1e-6,
        "the law makes a_r(k0) depend on V̄ (Δa = {expected:?})"
    );

    let mut args = ResimArgs::new(&scratch.record, ResimService::Planning);
    args.set = vec![set(&format!("strategy.v_bar={perturbed}"))];
    let report = resim_ok(&args);
    let text = report.to_string();
    assert!(!report.identical(), "V̄ = {perturbed} must diverge:\n{text}");
    let d = report.first_divergence().expect("a divergence");
    assert_eq!(
        (d.frame, d.vehicle, d.topic),
        (k0, 0, OutputTopic::Reference),
        "{text}"
    );
    assert!(
        text.starts_with(&format!(
            "first divergence at frame {k0} (t = {:.3} s), vehicle 0, topic /v0/reference: acceleration[",
            first.header.stamp_ns as f64 * 1e-9
        )),
        "{text}"
    );
    let DivergenceKind::Fields(fields) = &d.kind else {
        panic!("frame {k0} must be compared, not missing: {d:?}");
    };
    for axis in 0..3 {
        let name = format!("acceleration[{axis}]");
        let diff = fields.iter().find(|f| f.field == name);
        if expected[axis] == 0.0 {
            assert!(
                diff.is_none(),
                "{name} must not change (s_r has no {axis} part):\n{text}"
            );
            continue;
        }
        let Some(diff) = diff else {
            panic!("{name} must change by {}:\n{text}", expected[axis]);
        };
        let (FieldValue::Float(a), FieldValue::Float(b)) = (&diff.recorded, &diff.resim) else {
            panic!("{name} is a float: {diff:?}");
        };
        assert!(
            ((b - a) - expected[axis]).abs() < 1e-12,
            "{name}: Δ {} vs the law's {}",
            b - a,
            expected[axis]
        );
    }
    assert!(
        fields.iter().all(|f| f.field.starts_with("acceleration[")),
        "p_r(k0) and v_r(k0) do not depend on V̄:\n{text}"
    );
}

/// (d) An unknown key is an error naming it (before anything is re-run).
fn an_unknown_key_is_refused_by_name(scratch: &Scratch) {
    let mut args = ResimArgs::new(&scratch.record, ResimService::Planning);
    args.set = vec![set("strategy.no_such_gain=1.0")];
    match resim(&args) {
        Err(ResimError::Override(e @ OverrideError::UnknownKey { .. })) => {
            let msg = e.to_string();
            assert!(msg.contains("`strategy.no_such_gain`"), "{msg}");
        }
        Err(e) => panic!("expected an unknown-key error, got: {e}"),
        Ok(r) => panic!("an unknown key must be refused, got a report:\n{r}"),
    }
}
