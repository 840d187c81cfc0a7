#!/usr/bin/env python3
"""The gap of every strategy to the best known tour of each scale instance.

The best known total AoI of an instance is the lowest of every row planned for it: the scale
experiment (results/paper/scale.csv, every strategy at its default budget, and
scale_reference.csv, `ls` with 30 s), its sequel at M = 500 and 1000
(results/frontier/scale-large.csv, the same strategies' defaults), the long reference runs
of results/frontier/ (`reconstruct` with rc_replans 20000, `ls` with 120 s), the
quality-against-time runs of results/frontier/budgets/ (as candidates only) and
results/frontier/ils/table.csv (the current default, `ils` and `ls`, in one run) and the peers
(results/frontier/ortools/ortools.csv: OR-Tools' routing solver). Only instances
that a long run has planned are counted. Rows of the current defaults are labelled by their
strategy alone; the `reconstruct` and `ls` rows of the earlier runs by their file. Then the
same for the fresh seeds of results/frontier/ils/fresh*.csv, whose reference is the best of
those rows (long `ils` runs among them). Prints two Markdown tables.
"""
import csv
import glob
import os
from collections import defaultdict

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
CURRENT = "results/frontier/ils/table.csv"
# Every strategy at its default budget before `ils`: the current default and `ls` are in CURRENT.
EARLIER_DEFAULTS = {"results/paper/scale.csv", "results/frontier/scale-large.csv"}
# Not `bench` rows: anytime.py's timings of the anytime plans (whose final plans are the default's).
NOT_BENCH_FILES = {"results/frontier/anytime.csv"}


def read(paths):
    rows = []
    for path in paths:
        source = os.path.relpath(os.path.join(root, path), root)
        if source in NOT_BENCH_FILES:
            continue
        with open(os.path.join(root, source)) as f:
            for row in csv.DictReader(f):
                rows.append((source, int(row["clusters"]), int(row["instance_seed"]),
                             row["strategy"], float(row["total_aoi_s"])))
    return rows


def label(source, strategy):
    if source == CURRENT:
        return strategy
    if source in EARLIER_DEFAULTS and strategy not in ("reconstruct", "ls"):
        return strategy
    return f"{strategy} ({os.path.basename(source)})"


def table(rows, counted, best):
    gaps = defaultdict(lambda: defaultdict(list))
    for source, m, seed, strategy, aoi in rows:
        if (m, seed) in counted:
            gaps[m][label(source, strategy)].append(100.0 * (aoi / best[(m, seed)] - 1.0))
    print("| M | instances | row | mean gap to the best known (%) | largest (%) |")
    print("|---|---|---|---|---|")
    for m in sorted(gaps):
        for name in sorted(gaps[m], key=lambda l: (l != "reconstruct", l)):
            values = gaps[m][name]
            print(f"| {m} | {len(values)} | {name} | {sum(values) / len(values):.2f} "
                  f"| {max(values):.2f} |")


def rel(pattern):
    return sorted(os.path.relpath(p, root) for p in glob.glob(os.path.join(root, pattern)))


PEERS = ["results/frontier/ortools/ortools.csv"]
rows = read(["results/paper/scale.csv", "results/paper/scale_reference.csv"]
            + rel("results/frontier/*.csv") + [CURRENT]
            + [p for p in PEERS if os.path.exists(os.path.join(root, p))])
best = defaultdict(lambda: float("inf"))
# The quality-against-time runs (budgets/, budgets.py's table) count for the best known only.
for _, m, seed, _, aoi in read(rel("results/frontier/budgets/*.csv")):
    best[(m, seed)] = min(best[(m, seed)], aoi)
long_run = set()
for source, m, seed, strategy, aoi in rows:
    best[(m, seed)] = min(best[(m, seed)], aoi)
    if source.startswith("results/frontier/") and source not in EARLIER_DEFAULTS | {CURRENT} | set(PEERS):
        long_run.add((m, seed))
table(rows, long_run, best)

print()
fresh = read(rel("results/frontier/ils/fresh*.csv"))
fresh_best = defaultdict(lambda: float("inf"))
for _, m, seed, _, aoi in fresh:
    fresh_best[(m, seed)] = min(fresh_best[(m, seed)], aoi)
table([r for r in fresh if not r[0].endswith("fresh-long.csv")], set(fresh_best), fresh_best)
