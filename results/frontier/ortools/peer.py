#!/usr/bin/env python3
"""Google OR-Tools' routing solver as a peer, on the scale sets, scored by the planner itself.

For each instance (`gen --clusters M --seed 1000+i`): `candidates` writes every cluster's
candidate hover points; the model has one node per (cluster, candidate), one disjunction per
cluster (exactly one of its candidates, a prohibitive penalty for none), a time dimension, and
the AoI objective through soft bounds on the cumulative time. It routes the tour backwards, from the base: then a
cluster's packets age, until landing, by exactly the time from leaving the base to the end of
its hover, so with the transit into a node its flight and its hover, the total AoI is the sum
over clusters of node_count x cumul: a soft upper bound of 0 with coefficient node_count on each
node's cumul (the objective identity of the forward tour's soft lower bounds). The tour is reversed, then `score` evaluates it with the
planner's own objective. Time limits: the default's planning time on that instance in
results/frontier/ils/table.csv, and 10x it. Appends rows to ortools.csv in `bench`'s format.

Usage: .venv-eval/bin/python results/frontier/ortools/peer.py PLANNER M:COUNT ... (the
evaluation's virtual environment, not the tests': `python3 -m venv .venv-eval &&
.venv-eval/bin/pip install ortools`).
"""
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

from ortools.constraint_solver import pywrapcp, routing_enums_pb2

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..", "..")
OUT = os.path.join(HERE, "ortools.csv")
TABLE = os.path.join(ROOT, "results/frontier/ils/table.csv")
# Seconds to integer milliseconds: OR-Tools' costs are integers.
SCALE = 1000
NO_VISIT_PENALTY = 10**15
FIRST = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
METAHEURISTIC = "GUIDED_LOCAL_SEARCH"


def default_times():
    times = {}
    with open(TABLE) as f:
        for row in csv.DictReader(f):
            if row["strategy"] == "reconstruct":
                times[(int(row["clusters"]), int(row["instance_seed"]))] = float(row["planning_time_s"])
    return times


def solve(candidates, time_limit_s):
    speed = candidates["speed_mps"]
    assert candidates["packets_on_board"] == 0, "the scale sets start at the base"
    base = candidates["start_m"]
    nodes = [(base[0], base[1], 0.0, 0, None)]  # x, y, hover, node_count, global index
    disjunctions = []
    for cluster in candidates["clusters"]:
        members = []
        for c in cluster["candidates"]:
            members.append(len(nodes))
            nodes.append((c["x_m"], c["y_m"], c["hover_s"], cluster["node_count"], c["index"]))
        disjunctions.append(members)
    n = len(nodes)
    hover = [round(h * SCALE) for _, _, h, _, _ in nodes]
    # The transit into a node is the flight to it and its hover there, so a node's cumul is the
    # time from leaving the base to the end of its hover.
    transit = [[0] * n for _ in range(n)]
    for i, (xi, yi, _, _, _) in enumerate(nodes):
        row = transit[i]
        for j, (xj, yj, _, _, _) in enumerate(nodes):
            row[j] = round(((xi - xj) ** 2 + (yi - yj) ** 2) ** 0.5 / speed * SCALE) + hover[j]
    manager = pywrapcp.RoutingIndexManager(n, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    callback = routing.RegisterTransitMatrix(transit)
    # The tour's time as the arc cost guides the first solution and the guided local search's
    # penalties (about 1 / the sum of node counts of the AoI; the tour is re-scored without it).
    routing.SetArcCostEvaluatorOfAllVehicles(callback)
    horizon = sum(max(row) for row in transit)
    routing.AddDimension(callback, 0, horizon, True, "time")
    time_dimension = routing.GetDimensionOrDie("time")
    for members in disjunctions:
        routing.AddDisjunction([manager.NodeToIndex(m) for m in members], NO_VISIT_PENALTY, 1)
        for m in members:
            time_dimension.SetCumulVarSoftUpperBound(manager.NodeToIndex(m), 0, nodes[m][3])
    parameters = pywrapcp.DefaultRoutingSearchParameters()
    parameters.first_solution_strategy = FIRST
    parameters.local_search_metaheuristic = (
        getattr(routing_enums_pb2.LocalSearchMetaheuristic, METAHEURISTIC))
    parameters.time_limit.FromMilliseconds(max(1, round(time_limit_s * 1000)))
    solution = routing.SolveWithParameters(parameters)
    if solution is None:
        return None
    index, backwards = routing.Start(0), []
    while not routing.IsEnd(index):
        node = manager.IndexToNode(index)
        if node != 0:
            backwards.append(nodes[node][4])
        index = solution.Value(routing.NextVar(index))
    return list(reversed(backwards))


def run(planner, m, count, done, times):
    with tempfile.TemporaryDirectory() as scratch:
        for i in range(count):
            seed = 1000 + i
            labels = [(f"ortools-1x", 1.0), (f"ortools-10x", 10.0)]
            if all((m, seed, label) in done for label, _ in labels):
                continue
            instance = os.path.join(scratch, "instance.json")
            subprocess.run([planner, "gen", "--clusters", str(m), "--seed", str(seed), "--out", instance],
                           check=True, stdout=subprocess.DEVNULL)
            candidates = json.loads(subprocess.run([planner, "candidates", "--instance", instance],
                                                   check=True, capture_output=True, text=True).stdout)
            for label, factor in labels:
                if (m, seed, label) in done:
                    continue
                limit_s = factor * times[(m, seed)]
                started = time.monotonic()
                tour = solve(candidates, limit_s)
                elapsed_s = time.monotonic() - started
                if tour is None:
                    print(f"M = {m}, seed {seed}, {label}: no solution in {limit_s:.2f} s", file=sys.stderr)
                    continue
                tour_file = os.path.join(scratch, "tour.json")
                with open(tour_file, "w") as f:
                    json.dump({"points": tour}, f)
                scoring = subprocess.run(
                    [planner, "score", "--instance", instance, "--tour", tour_file],
                    capture_output=True, text=True)
                if scoring.returncode != 0:
                    print(f"M = {m}, seed {seed}, {label}: {scoring.stderr.strip()}", file=sys.stderr)
                    continue
                scored = json.loads(scoring.stdout)
                write_row(m, seed, label, scored["total_aoi_s"], elapsed_s)
                print(f"M = {m}, seed {seed}, {label}: {scored['total_aoi_s']:.1f} s of AoI in {elapsed_s:.2f} s")


def write_row(m, seed, label, aoi, elapsed_s):
    new = not os.path.exists(OUT)
    with open(OUT, "a", newline="") as f:
        writer = csv.writer(f)
        if new:
            writer.writerow(["clusters", "instance_seed", "strategy", "total_aoi_s", "planning_time_s"])
        writer.writerow([m, seed, label, aoi, elapsed_s])


def main():
    planner = sys.argv[1]
    done = set()
    if os.path.exists(OUT):
        with open(OUT) as f:
            done = {(int(r["clusters"]), int(r["instance_seed"]), r["strategy"]) for r in csv.DictReader(f)}
    times = default_times()
    for spec in sys.argv[2:]:
        m, count = (int(x) for x in spec.split(":"))
        run(planner, m, count, done, times)


if __name__ == "__main__":
    main()
