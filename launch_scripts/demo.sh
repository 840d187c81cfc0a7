#!/usr/bin/env bash
# Demo: starts the node and a simulated network of cluster heads, prints the plan, flies it with
# a simulated UAV that reports its state and meets two new heads mid-flight (the node replans
# the rest of the mission each time), stops the node and replays its recording. Everything runs
# in a private network namespace that has only loopback, so no DDS traffic leaves the machine.
# With --px4, the node flies a simulated PX4 itself (px4_bridge: offboard, PX4 v1.18's topics),
# in real time, over a few heads near the base: take-off, each hover, landing.
# Usage: launch_scripts/demo.sh [--px4] [CLUSTERS] [STRATEGY] [SEED]
set -euo pipefail
cd "$(dirname "$0")/.."
px4=false
if [ "${1:-}" = "--px4" ]; then
  px4=true
  shift
fi
clusters="${1:-12}"
strategy="${2:-reconstruct}"
seed="${3:-1}"
launch_scripts/install_build_deps.sh
cargo build --release --quiet
logs="$(mktemp -d)"
if $px4; then
  # Heads within 60 m of the base, so the real-time flight takes about half a minute.
  python3 - "$logs/heads.json" "${1:-4}" "$seed" <<'PY'
import json, random, sys
rng = random.Random(int(sys.argv[3]))
clusters = [{"id": i, "x": rng.uniform(-60, 60), "y": rng.uniform(-60, 60),
             "node_count": rng.choice([5, 10, 15])} for i in range(int(sys.argv[2]))]
json.dump({"start": {"x": 0, "y": 0}, "clusters": clusters}, open(sys.argv[1], "w"))
PY
  exec unshare -rn sh -c '
    set -e
    ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo
    export ROS_LOCALHOST_ONLY=1
    bin=target/release/uav-aoi-planner
    $bin node --ros-args --params-file config/uav_aoi_planner.yaml -p px4_bridge:=offboard \
      -p height_m:=15.0 -p "strategy:=$1" -p "log_dir:=$2" -p state_enabled:=false &
    node=$!
    $bin simulate-px4 --out "$2/px4.json" &
    px4=$!
    sleep 1
    $bin simulate-heads --instance "$2/heads.json"
    wait $px4 && echo "the simulated PX4 flew the plan and landed: $2/px4.json"
    kill -INT $node && wait $node
    echo "recording: $(ls "$2"/*/*.mcap)"
    $bin replay "$2"/*/*.mcap
  ' demo "$strategy" "$logs"
fi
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
