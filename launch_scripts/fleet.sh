#!/usr/bin/env bash
# A fleet planner and K simulated UAVs: one node in /fleet plans for uav1 ... uavK (reports on
# /fleet/cluster_reports, states on /uavK/uav_state, each UAV's share on /uavK/plan, the
# assignment on /fleet/fleet_plan, recorded into uav_aoi_logs/), and `simulate-fleet` reports
# the clusters of a drawn instance and flies every UAV's plan in accelerated time.
# Usage: launch_scripts/fleet.sh K [CLUSTERS [SEED]]
# With --no-simulation as the first argument, only the planner runs (for real UAVs):
#   launch_scripts/fleet.sh --no-simulation K [extra ROS arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
simulate=1
if [ "${1:-}" = "--no-simulation" ]; then
  simulate=0
  shift
fi
count="${1:?usage: fleet.sh [--no-simulation] K [CLUSTERS [SEED] | ROS arguments]}"
shift
uavs=$(seq -s, -f 'uav%g' 1 "$count")
cargo build --release --quiet
node_args=(--ros-args --params-file config/uav_aoi_planner.yaml -r __ns:=/fleet -p "fleet:=[${uavs//,/, }]")
if [ "$simulate" = 0 ]; then
  exec target/release/uav-aoi-planner node "${node_args[@]}" "$@"
fi
clusters="${1:-20}"
seed="${2:-1}"
target/release/uav-aoi-planner node "${node_args[@]}" &
planner=$!
trap 'kill -INT "$planner" 2>/dev/null; wait "$planner"' EXIT
echo "fleet planner in /fleet for $uavs (pid $planner)"
target/release/uav-aoi-planner simulate-fleet --uavs "$uavs" --clusters "$clusters" --seed "$seed" \
  --namespace /fleet --params-file config/uav_aoi_planner.yaml
