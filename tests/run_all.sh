#!/usr/bin/env bash
# Every test of the project: the Rust suites, then the independent Python checks (a
# cross-check of the spec's worked example, geography and mission files against pymap3d /
# pyproj / pymavlink, and Cyclone DDS / mcap-ros2-support / rosbags against the node). Installs the Python packages it needs into a virtual environment in the
# project (`.venv`, ignored by git), so an externally managed system Python is left alone.
set -euo pipefail
cd "$(dirname "$0")/.."
root_target=$(realpath -m "${CARGO_TARGET_DIR:-target}")

# The DDS tests run in a loopback-only network namespace: they need unshare and ip.
if ! command -v ip >/dev/null || ! command -v unshare >/dev/null; then
  apt-get update -qq && apt-get install -y -qq iproute2 util-linux >/dev/null
fi

launch_scripts/install_build_deps.sh
python3 tests/check_layers.py
cargo test --release --no-default-features   # the planning core alone: no burn, DDS or plotters
cargo test --release
# The demo's `cargo build --release` must reuse the build the tests just made.
if cargo build --release 2>&1 | grep -E "^\s*Compiling"; then
  echo "cargo build --release recompiled after cargo test: the feature pins in Cargo.toml are stale" >&2
  exit 1
fi
# The patched rustdds's and ros2-client's own tests of this project's changes (vendor/PATCHES.md); vendor is
# outside the workspace, so this is a build of its own, kept beside the project's.
(cd vendor/rustdds && CARGO_TARGET_DIR="$root_target/rustdds" \
  cargo test --release --features security --lib -- security:: network::util messages::submessages::data_frag rtps::fragment_assembler)
(cd vendor/ros2-client && CARGO_TARGET_DIR="$root_target/ros2-client" cargo test --release --lib node_options)
python3 tests/reference/worked_example.py
# The SROS2 keystore script (openssl only).
if ! command -v openssl >/dev/null; then
  apt-get update -qq && apt-get install -y -qq openssl >/dev/null
fi
bash tests/keystore.sh

venv=.venv
if [ ! -x "$venv/bin/python" ]; then
  rm -rf "$venv"
  if ! python3 -m venv "$venv" 2>/dev/null; then
    # Debian and Ubuntu ship venv's ensurepip separately.
    rm -rf "$venv"
    apt-get update -qq && apt-get install -y -qq python3-venv >/dev/null
    python3 -m venv "$venv"
  fi
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
# Latitude/longitude against pymap3d, pyproj and PX4's formulas; mission files read by pymavlink.
"$venv/bin/python" tests/python/geographic.py "${CARGO_TARGET_DIR:-target}/release/uav-aoi-planner"
"$venv/bin/python" tests/python/interop.py "${CARGO_TARGET_DIR:-target}/release/uav-aoi-planner"
# The services (parameters, ~/clear, lifecycle) called in rmw_cyclonedds_cpp's request/reply layout.
"$venv/bin/python" tests/python/cyclone_services.py "${CARGO_TARGET_DIR:-target}/release/uav-aoi-planner"
# Two hosts (network namespaces joined by a veth pair): ROS_STATIC_PEERS and the discovery ranges.
"$venv/bin/python" tests/python/discovery.py "${CARGO_TARGET_DIR:-target}/release/uav-aoi-planner"
# SROS2 on two hosts: the secured node, an operator, peers without or with bad credentials, and
# Cyclone DDS 0.10 and Fast DDS 2.9 peers (C and C++, built by the script against Debian's
# packages).
if ! command -v idlc >/dev/null || ! command -v fastddsgen >/dev/null || ! command -v g++ >/dev/null \
  || [ ! -e /usr/include/fastdds/dds/domain/DomainParticipant.hpp ]; then
  apt-get update -qq
  apt-get install -y -qq cyclonedds-dev cyclonedds-tools libfastrtps-dev fastddsgen gcc g++ >/dev/null
fi
"$venv/bin/python" tests/python/security.py "${CARGO_TARGET_DIR:-target}/release/uav-aoi-planner"
