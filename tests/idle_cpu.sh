#!/usr/bin/env bash
# Benchmark, not a test: the node's CPU use with no traffic at all, per thread and in total, as a
# percentage of one core (from /proc/<pid>/task/*/schedstat), measured after a 5 s start-up.
# It runs inside a network namespace with only loopback (no DDS traffic leaves the machine) and
# prints the load average first: measure on an otherwise idle machine.
# Usage: tests/idle_cpu.sh [SECONDS [ROS arguments for the node...]]
#   tests/idle_cpu.sh 30
#   tests/idle_cpu.sh 30 -r __ns:=/fleet -p "fleet:=[uav1, uav2, uav3]"
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${UAV_AOI_PLANNER_LOOPBACK_NETNS:-}" ]; then
  cargo build --release --quiet
  exec env UAV_AOI_PLANNER_LOOPBACK_NETNS=1 unshare -rn "$0" "$@"
fi
ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo
export ROS_LOCALHOST_ONLY=1
seconds="${1:-30}"
shift || true
logs=$(mktemp -d)
trap 'rm -rf "$logs"' EXIT
target/release/uav-aoi-planner node --ros-args --params-file config/uav_aoi_planner.yaml \
  -p "log_dir:=$logs" "$@" &
pid=$!
sample() {
  for task in /proc/"$pid"/task/*; do
    echo "$(tr ' ' '_' < "$task/comm") $(cut -d' ' -f1 "$task/schedstat")"
  done
}
sleep 5
before=$(sample)
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
sleep "$seconds"
after=$(sample)
kill -INT "$pid"
wait "$pid"
paste <(echo "$before") <(echo "$after") | awk -v s="$seconds" '
  { share = ($4 - $2) / (s * 1e9) * 100; total += share; printf "%-16s %.3f %% of a core\n", $1, share }
  END { printf "total            %.3f %% of a core over %s s\n", total, s }'
