#!/usr/bin/env bash
# The default (`reconstruct`: rounds then an `ils` finish, `ils` alone above 200 clusters), `ils`
# and `ls`, each at its default, in one run on the scale sets (the instances of the best known
# tours): table.csv. Then the same on fresh seeds that no reference run has seen (fresh.csv),
# with long `ils` runs as their reference (fresh-long.csv). A row already in a CSV is not
# planned again: delete the CSVs to rerun. `python3 results/frontier/gaps.py` reads them all.
set -euo pipefail
cd "$(dirname "$0")/../../.."
planner=${PLANNER:-target/release/uav-aoi-planner}
out=results/frontier/ils
for spec in 45:20 60:20 100:20 150:10 200:3 500:3 1000:2; do
    "$planner" bench --clusters "${spec%%:*}" --instances "${spec##*:}" \
        --strategies reconstruct,ils,ls --csv "$out/table.csv"
done
for spec in 100:5 500:2; do
    "$planner" bench --clusters "${spec%%:*}" --instances "${spec##*:}" --seed 7000 \
        --strategies reconstruct,ils,ls --csv "$out/fresh.csv"
done
printf 'uav_aoi_planner:\n  ros__parameters:\n    ils_kicks: 100000\n' > "$out/long.yaml"
for spec in 100:5 500:2; do
    "$planner" bench --clusters "${spec%%:*}" --instances "${spec##*:}" --seed 7000 \
        --strategies ils --params-file "$out/long.yaml" --csv "$out/fresh-long.csv"
done
