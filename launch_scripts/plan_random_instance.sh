#!/usr/bin/env bash
# Builds the planner, draws a random instance from the paper's distribution and plans it.
# Usage: launch_scripts/plan_random_instance.sh [CLUSTERS] [STRATEGY] [SEED]
set -euo pipefail
cd "$(dirname "$0")/.."
clusters="${1:-20}"
strategy="${2:-reconstruct}"
seed="${3:-1}"
cargo build --release --quiet
work="$(mktemp -d)"
./target/release/uav-aoi-planner gen --clusters "$clusters" --seed "$seed" --out "$work/instance.json"
./target/release/uav-aoi-planner plan --instance "$work/instance.json" --strategy "$strategy" \
  --params-file config/uav_aoi_planner.yaml --out "$work/plan.json"
echo "instance: $work/instance.json"
echo "plan:     $work/plan.json"
python3 - "$work/plan.json" <<'PY'
import json, sys
plan = json.load(open(sys.argv[1]))
print(f"status {plan['status']}, strategy {plan['strategy']}, {len(plan['waypoints'])} waypoints")
print(f"total AoI {plan['total_aoi']:.1f} s, oldest packet {plan['oldest_aoi']:.1f} s, "
      f"mission {plan['mission_time']:.1f} s, energy {plan['energy'] / 1e3:.1f} kJ, "
      f"planned in {plan['planning_time'] * 1e3:.1f} ms")
for w in plan["waypoints"]:
    print(f"  cluster {w['cluster_id']:>3}: ({w['x']:8.1f}, {w['y']:8.1f}) m, "
          f"arrive {w['time_from_start']:7.1f} s, hover {w['hover_duration']:5.1f} s")
PY
