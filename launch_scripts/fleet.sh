#!/usr/bin/env bash
# Runs a fleet of N planners, one per UAV, in namespaces /uav1 ... /uavN (topics
# /uavK/cluster_reports, /uavK/plan, ...), each recording into uav_aoi_logs/. Ctrl-C stops all.
# Usage: launch_scripts/fleet.sh N [extra ROS arguments for every planner]
set -euo pipefail
cd "$(dirname "$0")/.."
count="${1:?usage: fleet.sh N [ROS arguments]}"
shift
cargo build --release --quiet
pids=()
trap 'kill -INT "${pids[@]}" 2>/dev/null; wait' INT TERM
for k in $(seq 1 "$count"); do
  target/release/uav-aoi-planner node --ros-args --params-file config/uav_aoi_planner.yaml \
    -r "__ns:=/uav$k" "$@" &
  pids+=("$!")
  echo "planner $k: namespace /uav$k (pid $!)"
done
wait
