//! Determinism: the same scenario and seed give identical recorded payloads, every
//! channel, every message (the wall-clock statistics on `/stats` excepted), however
//! the OS schedules the processes; another seed changes the sensor noise.

use crate::support::{aviary, shipped_scenario, Recording, Scratch};

/// The default scenario with range noise, so the seed matters.
fn noisy(scratch: &Scratch) -> std::path::PathBuf {
    scratch.scenario_variant(
        &shipped_scenario("default.toml"),
        "noisy",
        &[("rate_hz = 30.0", "rate_hz = 30.0\nnoise_std = 0.01")],
    )
}

fn record(scratch: &Scratch, scenario: &std::path::Path, seed: &str, tag: &str) -> Recording {
    let path = scratch.dir.join(format!("{tag}.mcap"));
    let run = format!("{}-{tag}", scratch.run);
    let out = aviary(
        &[
            "run".as_ref(),
            scenario.as_os_str(),
            "--seed".as_ref(),
            seed.as_ref(),
            "--run".as_ref(),
            run.as_ref(),
            "--record".as_ref(),
            path.as_os_str(),
        ],
        scratch,
    );
    assert_eq!(out.code(), Some(0), "{}", out.transcript());
    Recording::read(&path)
}

#[test]
fn the_same_seed_gives_identical_recordings_and_another_seed_does_not() {
    let scratch = Scratch::new("determinism");
    let scenario = noisy(&scratch);
    let a = record(&scratch, &scenario, "7", "a").payloads();
    let b = record(&scratch, &scenario, "7", "b").payloads();
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "different channels"
    );
    for (channel, msgs) in &a {
        let other = &b[channel];
        assert_eq!(msgs.len(), other.len(), "{channel}: message counts differ");
        if let Some(i) = (0..msgs.len()).find(|&i| msgs[i] != other[i]) {
            panic!("{channel}: message #{i} differs between two runs with seed 7");
        }
    }
    let c = record(&scratch, &scenario, "8", "c").payloads();
    assert_ne!(
        a["/v0/cloud"], c["/v0/cloud"],
        "seed 8 produced the same noisy clouds as seed 7"
    );
}
