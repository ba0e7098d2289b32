#!/usr/bin/env bash
# Aviary's test command (the README's second set-up command; .ci/run calls it):
#  1. builds every binary of the workspace (the end-to-end tests launch them),
#  2. runs every test: unit and property tests of the laws, closed-loop tests, and the
#     end-to-end tests that start the real process group and read its MCAP back,
#  3. records the default scenario and decodes it with the official Python MCAP
#     readers (mcap + mcap-ros2-support, what Foxglove's ROS 2 decoding follows).
set -euo pipefail
cd "$(dirname "$0")/.."

# Python tools first: the end-to-end tests attach a Python process (PyPI iceoryx2,
# pinned to the Rust crate's version) and the codegen test imports the generated module.
venv=target/py-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check \
    "iceoryx2==0.10.0" "mcap==1.6.0" "mcap-ros2-support==0.6.0" \
    "mcap-protobuf-support==0.6.0" "protobuf==7.37.0"
export AVIARY_PYTHON="$PWD/$venv/bin/python"
export PYTHON="$AVIARY_PYTHON"

# Browser-side checks (tests/node: the report page in headless Chromium, live-view
# clients): Node packages from the committed lock, and Debian's Chromium.
lock_sum=$(sha256sum tests/node/package-lock.json | cut -d' ' -f1)
if [ ! -d tests/node/node_modules ] \
    || [ "$(cat tests/node/node_modules/.aviary-lock-sha256 2>/dev/null)" != "$lock_sum" ]; then
    npm ci --prefix tests/node --no-audit --no-fund
    echo "$lock_sum" > tests/node/node_modules/.aviary-lock-sha256
fi
if [ ! -x /usr/bin/chromium ]; then
    if [ "$(id -u)" = 0 ]; then
        apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium
    else
        echo "scripts/test.sh: Chromium is missing: run \`sudo apt-get install -y chromium\`" >&2
        exit 1
    fi
fi

cargo build --release --workspace --bins
cargo test --release --workspace
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
./target/release/aviary run --run "pycheck-$$" --record "$work/default.mcap"
"$venv/bin/python" scripts/check_mcap.py "$work/default.mcap"
"$venv/bin/python" scripts/check_foxglove.py "$work/default.mcap"
./target/release/aviary report "$work/default.mcap" --out "$work/report"
