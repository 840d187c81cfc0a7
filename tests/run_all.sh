#!/usr/bin/env bash
# Every test of the project: the Rust suites, then the independent Python checks (a
# cross-check of the spec's worked example, and Cyclone DDS / mcap-ros2-support / rosbags
# against the node). Installs the Python packages it needs.
set -euo pipefail
cd "$(dirname "$0")/.."

# The DDS tests run in a loopback-only network namespace: they need unshare and ip.
if ! command -v ip >/dev/null || ! command -v unshare >/dev/null; then
  apt-get update -qq && apt-get install -y -qq iproute2 util-linux >/dev/null
fi

cargo test --release
python3 tests/reference/worked_example.py
python3 -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
python3 tests/python/interop.py target/release/uav-aoi-planner
