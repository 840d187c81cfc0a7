#!/usr/bin/env bash
# `ils` against `ls` at their defaults, in one run on the scale sets (the instances of the best
# known tours), then on fresh seeds (instances no reference run has seen): ils.csv, fresh.csv.
set -euo pipefail
cd "$(dirname "$0")/../../.."
planner=${PLANNER:-target/release/uav-aoi-planner}
out=results/frontier/ils
for spec in 45:20 60:20 100:20 150:10 200:3 500:3 1000:2; do
    "$planner" bench --clusters "${spec%%:*}" --instances "${spec##*:}" --strategies ils,ls --csv "$out/ils.csv"
done
for spec in 100:5 500:2; do
    "$planner" bench --clusters "${spec%%:*}" --instances "${spec##*:}" --seed 7000 --strategies ils,ls,reconstruct --csv "$out/fresh.csv"
done
