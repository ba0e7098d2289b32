//! Re-simulating the consensus role against a real swarm recording (`aviary resim
//! --service consensus`): the n = 20 case over a lossy, late radio (10 % loss, 2-step
//! delay) is recorded with 4 consensus processes, then
//!
//! - re-running every consensus process on the recorded `swarm/state` reproduces every
//!   agent's beacon, law record and command bit for bit, with the recorded grouping
//!   and with 1 and 20 processes (the grouping never reaches the law, the radio's
//!   draws included);
//! - k_G × 1.2 diverges at the first consensus frame for every agent, and only where
//!   the law says: f_G (eq. `equ:ch8:goal_gradient`, linear in k_G) scales by exactly
//!   1.2 while f_α (the separation term) and every beacon (a function of the state
//!   alone) stay identical;
//! - `--service planning` on a swarm recording is refused, naming the service to use.

use aviary_interfaces::msgs::{AccelerationCommand, AgentState};
use aviary_supervisor::resim::{
    resim, DivergenceKind, FieldValue, OutputTopic, ResimArgs, ResimError, ResimReport,
    ResimService, SetOverride,
};

use crate::flocking::{n20, record};
use crate::support::Scratch;

fn resim_ok(args: &ResimArgs) -> ResimReport {
    resim(args).unwrap_or_else(|e| panic!("resim {:?} failed: {e}", args.set))
}

fn with_set(file: &std::path::Path, set: &str) -> ResimArgs {
    let mut args = ResimArgs::new(file, ResimService::Consensus);
    args.set = vec![set
        .parse::<SetOverride>()
        .unwrap_or_else(|e| panic!("`{set}` should parse: {e}"))];
    args
}

/// Outputs of `topic` summed over the agents: (compared, identical).
fn totals(report: &ResimReport, topic: OutputTopic) -> (u64, u64) {
    report
        .topics
        .iter()
        .filter(|((_, t), _)| *t == topic)
        .fold((0, 0), |(c, i), (_, s)| (c + s.compared, i + s.identical))
}

#[test]
fn consensus_resim_reproduces_a_lossy_swarm_run_and_finds_a_perturbed_gain() {
    let scratch = Scratch::new("resim-swarm");
    let (rec, t) = record(&scratch, &n20(&scratch, Some(5)), "run");
    assert!(
        t.contains("spawned consensus process 3 (agents 15–19)"),
        "{t}"
    );
    let file = scratch.dir.join("run.mcap");
    let states = rec.swarm::<AgentState>("/swarm/state");
    let commands: usize = rec
        .swarm::<AccelerationCommand>("/swarm/acceleration")
        .iter()
        .map(|(_, c)| c.len())
        .sum();
    assert!(commands >= 20 * 300, "{commands} recorded commands");

    // Bit for bit, with the recorded grouping and with 20 and 1 processes.
    let args = ResimArgs::new(&file, ResimService::Consensus);
    for (args, processes) in [
        (args, 4),
        (with_set(&file, "consensus.agents_per_process=1"), 20),
        (with_set(&file, "consensus.agents_per_process=20"), 1),
    ] {
        let report = resim_ok(&args);
        let text = report.to_string();
        assert!(
            report.identical(),
            "{processes} processes diverged:\n{text}"
        );
        assert!(
            text.contains(&format!("{processes} consensus process(es)")),
            "{text}"
        );
        assert_eq!(report.inputs, states.len() as u64, "{text}");
        for topic in [
            OutputTopic::Acceleration,
            OutputTopic::Flocking,
            OutputTopic::Beacon,
        ] {
            assert_eq!(
                totals(&report, topic),
                (commands as u64, commands as u64),
                "{topic:?}\n{text}"
            );
        }
    }

    // k_G × 1.2: the first consensus frame diverges, for every agent, in f_G × 1.2.
    let mut args = with_set(&file, "strategy.k_G=0.9");
    args.max_report = 0;
    let report = resim_ok(&args);
    let text = report.to_string();
    let k0 = states[0].0.header.frame;
    assert!(
        text.starts_with(&format!(
            "first divergence at frame {k0} (t = 0.000 s), agent 0, topic /swarm/flocking: "
        )),
        "{text}"
    );
    assert_eq!(
        totals(&report, OutputTopic::Beacon).1,
        commands as u64,
        "{text}"
    );
    assert_eq!(report.first_per_vehicle.len(), 20, "{text}");
    for (agent, d) in &report.first_per_vehicle {
        assert_eq!(
            (d.frame, d.topic),
            (k0, OutputTopic::Flocking),
            "agent {agent}"
        );
        let DivergenceKind::Fields(fields) = &d.kind else {
            panic!("agent {agent}: {:?}", d.kind);
        };
        assert!(
            !fields.iter().any(|f| f.field.starts_with("f_alpha")),
            "agent {agent}: f_α moved: {fields:?}"
        );
        let goal: Vec<_> = fields
            .iter()
            .filter(|f| f.field.starts_with("f_goal["))
            .collect();
        assert_eq!(goal.len(), 3, "agent {agent}: {fields:?}");
        for f in goal {
            let (FieldValue::Float(r), FieldValue::Float(s)) = (&f.recorded, &f.resim) else {
                panic!("{f:?}");
            };
            assert!(
                (s - 1.2 * r).abs() <= 1e-12 * r.abs().max(1.0),
                "agent {agent} {}: {r} → {s}",
                f.field
            );
        }
    }

    // Planning is not a swarm run's role.
    let err = resim(&ResimArgs::new(&file, ResimService::Planning))
        .expect_err("a swarm recording has no planning role");
    assert!(matches!(err, ResimError::SwarmRun { agents: 20 }), "{err}");
    assert!(err.to_string().contains("--service consensus"), "{err}");
}
