//! Re-simulation of a chapter-4 recording (`aviary resim --service planning` of a
//! `reactive_ch4` run, the strategy taken from the recorded `[strategy] kind`):
//! ch4_single_ellipsoid is recorded once; the planning role re-run on its states and
//! obstacles reproduces every steering command, avoidance state and mode switch bit
//! for bit, and a changed d₀ diverges exactly where the ch4 law says, after the first
//! avoidance switch; `aviary resim` exits 0 and 1 for the two.

use aviary_interfaces::msgs::{event_kind, AvoidanceState, Event};
use aviary_interfaces::scenario::Scenario;
use aviary_planning::node::EVENT_SOURCE;
use aviary_planning::saturation;
use aviary_supervisor::resim::{
    resim, DivergenceKind, OutputTopic, ResimArgs, ResimReport, ResimService,
};

use crate::support::{
    assert_nothing_left, aviary, run, shipped_scenario, spawned_pids, Recording, Scratch,
};

const SCENARIO: &str = "ch4_single_ellipsoid.toml";
/// The perturbed d₀ [m] (the scenario's is 1.0).
const D0: f64 = 1.2;

fn resim_ok(args: &ResimArgs) -> ResimReport {
    resim(args).unwrap_or_else(|e| panic!("resim of the ch4 recording failed: {e}"))
}

#[test]
fn resim_reproduces_a_ch4_recording_and_finds_where_a_changed_d0_diverges() {
    let scratch = Scratch::new("resim-ch4");
    let out = run(&shipped_scenario(SCENARIO), &scratch);
    let t = out.transcript();
    assert_eq!(out.code(), Some(0), "the ch4 run must succeed\n{t}");
    assert_nothing_left(&scratch, &spawned_pids(&out.stderr), &t);
    let rec = Recording::read(&scratch.record);
    let scenario = Scenario::from_file(shipped_scenario(SCENARIO)).expect("shipped scenario");

    planning_reproduces_the_recording(&scratch, &rec);
    let k = a_changed_d0_diverges_where_the_sliding_variable_leaves_saturation(
        &scratch, &rec, &scenario,
    );
    the_command_exits_0_when_identical_and_1_on_a_divergence(&scratch, k);
}

/// Frames of the planning role's mode switches in the recording.
fn switch_frames(rec: &Recording) -> Vec<u64> {
    rec.decode::<Event>("/v0/events")
        .iter()
        .filter(|e| e.kind == event_kind::MODE_SWITCH && e.source_str() == EVENT_SOURCE)
        .map(|e| e.header.frame)
        .collect()
}

/// (1) No override: every recorded steering command, avoidance state and mode switch.
fn planning_reproduces_the_recording(scratch: &Scratch, rec: &Recording) {
    let report = resim_ok(&ResimArgs::new(&scratch.record, ResimService::Planning));
    let text = report.to_string();
    assert!(report.identical(), "ch4 planning resim diverged:\n{text}");
    assert!(text.starts_with("no divergence: "), "{text}");
    assert!(text.contains("planning resim (reactive_ch4) of "), "{text}");

    let steering = rec.count("/v0/steering") as u64;
    let avoidance = rec.count("/v0/avoidance") as u64;
    let switches = switch_frames(rec).len() as u64;
    assert!(
        steering > 0 && avoidance == steering,
        "one of each per step"
    );
    assert!(switches > 0, "the ellipsoid makes R1 fire");
    let stats = |t| report.topics.get(&(0, t)).copied().unwrap_or_default();
    assert_eq!(stats(OutputTopic::Steering).identical, steering, "{text}");
    assert_eq!(stats(OutputTopic::Avoidance).identical, avoidance, "{text}");
    assert_eq!(stats(OutputTopic::ModeSwitch).identical, switches, "{text}");
    assert_eq!(report.frames_compared, steering, "{text}");
    assert!(
        !report.topics.contains_key(&(0, OutputTopic::Fault)),
        "no planning fault on either side\n{text}"
    );
    // Fed: the states and the obstacles, not the perceptions the run also recorded.
    let fed = rec.count("/v0/state") + rec.count("/v0/obstacles");
    assert_eq!(report.inputs, fed as u64, "{text}");
}

/// (2) d₀ = 1.2. σ_d = ḋ + χ(d − d₀) with χ(c) = γ clamp(c, ±δ): while the sensed d
/// ≥ 1.2 + δ both d₀ saturate χ at γδ, so σ_d — and with it every output (M2 does not
/// read d₀, R1 fires at C, R2 and the guard need d below 1.2 + δ) — is unchanged. The
/// first divergent step k is the first whose d (recorded in the avoidance state) makes
/// the two χ differ; it is in `sliding_variable`, and it comes after R1's switch to M1
/// (at d ≈ C > 1.2 + δ). Returns k.
fn a_changed_d0_diverges_where_the_sliding_variable_leaves_saturation(
    scratch: &Scratch,
    rec: &Recording,
    scenario: &Scenario,
) -> u64 {
    let p = aviary_planning::strategies::ch4_params(scenario).expect("ch4 strategy");
    let chi = |d: f64, d0: f64| saturation(d - d0, p.gamma, p.delta);
    let k = rec
        .decode::<AvoidanceState>("/v0/avoidance")
        .iter()
        .find(|a| chi(a.distance, p.d0) != chi(a.distance, D0))
        .map(|a| a.header.frame)
        .expect("the vehicle comes closer than d₀' + δ");
    let first_switch = switch_frames(rec)[0];
    assert!(
        0 < first_switch && first_switch < k,
        "R1 at frame {first_switch}, χ differs from frame {k}"
    );

    let mut args = ResimArgs::new(&scratch.record, ResimService::Planning);
    args.set = vec![format!("strategy.d0={D0}").parse().expect("a valid --set")];
    args.max_report = usize::MAX;
    let report = resim_ok(&args);
    let text = report.to_string();
    let summary = text.lines().take(8).collect::<Vec<_>>().join("\n");
    assert!(!report.identical(), "d₀ = {D0} must diverge:\n{summary}");
    let d = report.first_divergence().expect("a divergence");
    assert_eq!(
        (d.frame, d.vehicle, d.topic),
        (k, 0, OutputTopic::Avoidance),
        "{summary}"
    );
    assert!(
        text.starts_with(&format!(
            "first divergence at frame {k} (t = {:.3} s), vehicle 0, topic /v0/avoidance: \
             sliding_variable: ",
            d.time_s()
        )),
        "{summary}"
    );
    let DivergenceKind::Fields(fields) = &d.kind else {
        panic!("frame {k} must be compared, not missing: {d:?}");
    };
    for f in fields {
        let law = f.field == "sliding_variable"
            || f.field == "constraint"
            || f.field.starts_with("turn_rate[");
        assert!(
            law,
            "only σ_d and what u takes from it: {}\n{summary}",
            f.field
        );
    }
    // The commands change too, never before k.
    let steering = report.topics[&(0, OutputTopic::Steering)];
    assert!(steering.divergent > 0, "{summary}");
    let first_steering = report
        .divergences
        .iter()
        .find(|d| d.topic == OutputTopic::Steering)
        .expect("listed (--max-report unbounded)");
    assert!(first_steering.frame >= k, "{summary}");
    // R1's switch, before k, is reproduced.
    assert!(
        report.topics[&(0, OutputTopic::ModeSwitch)].identical >= 1,
        "{summary}"
    );
    k
}

/// (3) The command line: exit 0 and "no divergence" at `--tolerance 0`, exit 1 and the
/// first divergent frame with the override.
fn the_command_exits_0_when_identical_and_1_on_a_divergence(scratch: &Scratch, k: u64) {
    let file = scratch.record.display().to_string();
    let base = ["resim", &file, "--service", "planning", "--tolerance", "0"];
    let same = aviary(&base, scratch);
    assert_eq!(same.code(), Some(0), "{}", same.transcript());
    assert!(
        same.stdout.starts_with("no divergence: "),
        "{}",
        same.transcript()
    );

    let set = format!("strategy.d0={D0}");
    let changed = aviary(&[&base[..], &["--set", &set]].concat(), scratch);
    assert_eq!(changed.code(), Some(1), "{}", changed.transcript());
    assert!(
        changed
            .stdout
            .starts_with(&format!("first divergence at frame {k} ")),
        "{}",
        changed.transcript()
    );
}
