#!/usr/bin/env bash
# Aviary's benchmarks (see BENCHMARKS.md for what each measures and the last results):
#  1. bus hop between two processes: Aviary's typed bus vs bare iceoryx2 vs a serde
#     binary format over a Unix domain socket, 64 B / 64 KiB / 1 MiB;
#  2. the lockstep chain sim → sensing → planning → control → sim with trivial stages
#     vs the same number of bare cross-process wake-ups;
#  3. the whole stack: real-time factor of the default scenario (repeated runs), and the
#     recorder's sustained MB/s at growing camera rates with a no-drop check;
#  4. criterion benchmarks: depth camera rays/s, physics steps/s, planner and
#     controller steps.
# Every ratio is against a baseline measured in the same invocation.
#
#   ./scripts/bench.sh            full run (several minutes), JSON under target/bench/
#   ./scripts/bench.sh --quick    seconds: a smoke test that the harness still works
#                                 (asserts nothing about speed; CI runs it)
set -euo pipefail
cd "$(dirname "$0")/.."

quick=()
if [ "${1:-}" = "--quick" ]; then
    quick=(--quick)
fi
out=target/bench
mkdir -p "$out"

cargo build --release --workspace --bins
bench=./target/release/aviary-bench
lscpu 2>/dev/null | grep -E "^(Model name|CPU\(s\))" || true

echo "== 1. bus hop =="
"$bench" bus-hop "${quick[@]}" --json "$out/bus-hop.json"
echo "== 2. lockstep chain =="
"$bench" lockstep "${quick[@]}" --json "$out/lockstep.json"
echo "== 3. whole stack =="
"$bench" rtf "${quick[@]}"
"$bench" recorder "${quick[@]}"
echo "== 3b. ch8 swarms, 10 to 1,000 agents =="
"$bench" swarm "${quick[@]}" --json "$out/swarm.json"
echo "== 4. criterion: camera, physics, laws =="
# `--bench '*'`: only the criterion targets (`--benches` would also run every unit-test
# harness in release).
if [ ${#quick[@]} -gt 0 ]; then
    # Criterion's test mode: every benchmark runs once.
    cargo bench --workspace --bench '*' -- --test
else
    cargo bench --workspace --bench '*'
fi
