#!/usr/bin/env python3
"""Two UAVs with unequal batteries: 0.6 and 1.4 times what a UAV of the unbudgeted searched split
spends, on 5 seeded instances at M = 40 and 100, planned by two builds of the CLI (the default
allocation; `--strategy ils`, whose budget counts kicks, not seconds, so that the figures but the
times are the same on any machine), one line per instance: M, seed, then for each build the
share of the packets collected (%), the fleet total AoI (s) and the planning time (s).

Usage: results/fleet/energy/unequal.py BEFORE_BINARY AFTER_BINARY
"""
import json
import subprocess
import sys
import tempfile


def main():
    before, after = sys.argv[1], sys.argv[2]
    folder = tempfile.mkdtemp()
    path = lambda name: f"{folder}/{name}.json"  # noqa: E731
    summary = {}
    for clusters in [40, 100]:
        for seed in range(1000, 1005):
            subprocess.run([after, "gen", "--clusters", str(clusters), "--seed", str(seed),
                            "--out", path("instance")], check=True, capture_output=True)
            instance = json.load(open(path("instance")))
            instance["uavs"] = [{"id": "a"}, {"id": "b"}]
            json.dump(instance, open(path("fleet"), "w"))
            subprocess.run([after, "plan", "--instance", path("fleet"), "--strategy", "ils",
                            "--out", path("free")], check=True, capture_output=True)
            mean_j = json.load(open(path("free")))["energy"] / 2
            for uav, fraction in zip(instance["uavs"], (0.6, 1.4)):
                uav["energy_budget_j"] = fraction * mean_j
            json.dump(instance, open(path("budgeted"), "w"))
            packets = sum(c["node_count"] for c in instance["clusters"])
            line = [str(clusters), str(seed)]
            for name, binary in (("before", before), ("after", after)):
                subprocess.run([binary, "plan", "--instance", path("budgeted"), "--strategy", "ils",
                                "--out", path("plan")], check=True, capture_output=True)
                plan = json.load(open(path("plan")))
                collected = sum(w["node_count"] for p in plan["plans"] for w in p["waypoints"])
                figures = (100 * collected / packets, plan["total_aoi"], plan["planning_time"])
                summary.setdefault((clusters, name), []).append(figures)
                line += [f"{figures[0]:.2f}", f"{figures[1]:.1f}", f"{figures[2]:.2f}"]
            print(",".join(line), flush=True)
    for (clusters, name), rows in sorted(summary.items()):
        n = len(rows)
        print(f"# M = {clusters}, {name}: packets {sum(r[0] for r in rows) / n:.2f} %, "
              f"AoI {sum(r[1] for r in rows) / n:.0f} s, time {sum(r[2] for r in rows) / n:.2f} s")


if __name__ == "__main__":
    main()
