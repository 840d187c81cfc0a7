#!/usr/bin/env bash
# Demo: starts the node and a simulated network of cluster heads, prints the plan, flies it with
# a simulated UAV that reports its state and meets two new heads mid-flight (the node replans
# the rest of the mission each time), stops the node and replays its recording. Everything runs in a private network namespace that has only
# loopback, so no DDS traffic leaves the machine.
# Usage: launch_scripts/demo.sh [CLUSTERS] [STRATEGY] [SEED]
set -euo pipefail
cd "$(dirname "$0")/.."
clusters="${1:-12}"
strategy="${2:-reconstruct}"
seed="${3:-1}"
launch_scripts/install_build_deps.sh
cargo build --release --quiet
logs="$(mktemp -d)"
exec unshare -rn sh -c '
  set -e
  ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo
  export ROS_LOCALHOST_ONLY=1
  bin=target/release/uav-aoi-planner
  $bin node --ros-args --params-file config/uav_aoi_planner.yaml \
    -p "strategy:=$2" -p "log_dir:=$4" &
  node=$!
  $bin simulate-heads --clusters "$1" --seed "$3"
  $bin simulate-flight --clusters "$1" --seed "$3" --time-scale 500 --out "$4/flight.json"
  kill -INT $node && wait $node
  echo "recording: $(ls "$4"/*/*.mcap)"
  $bin replay "$4"/*/*.mcap
' demo "$clusters" "$strategy" "$seed" "$logs"
