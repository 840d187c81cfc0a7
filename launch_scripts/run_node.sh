#!/usr/bin/env bash
# Runs the ROS 2 node with config/uav_aoi_planner.yaml. Extra arguments are ROS arguments:
#   launch_scripts/run_node.sh -r __ns:=/uav3 -p strategy:=exact
# DDS reaches the network unless ROS_LOCALHOST_ONLY=1 (or ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
exec target/release/uav-aoi-planner node --ros-args --params-file config/uav_aoi_planner.yaml "$@"
