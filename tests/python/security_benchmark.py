#!/usr/bin/env python3
"""Benchmark, not a test: SROS2 against plain DDS, in one run, on the two hosts of security.py.

For each mode (plain, then secured with SROS2's default governance), RUNS times:
- start to plan: the node runs on host A; `simulate-heads` starts on host B and reports the
  clusters of an instance until a plan covering them comes back. From the peer's start to that
  plan: participant creation, discovery, (secured) the handshake and key exchange, the reports
  and the plan. The node plans with `ls` for 0.2 s, the same in both modes.
- report to plan, with the independent peers (tests/peers: Cyclone DDS 0.10 and Fast DDS 2.9,
  built as security.py builds them) and PEER_CLUSTERS clusters: the peer reports every 0.5 s;
  "matched" is the time from its start to its report writer and plan reader both matching the
  node (the handshake, secured), "report to plan" from its first report written after that
  to the plan covering its reports (for a secured peer this still includes the endpoints' key
  exchange on the node's side: the node's reader can only read the peer's writer once it has
  that writer's keys).
- node CPU while idle: the node's CPU time (every thread, /proc/<pid>/task/*/schedstat) over
  IDLE_SECONDS with no peer, after a 5 s start-up, as a share of one core.

Prints the median and range of each, and the ratios secured / plain. Measure on an otherwise
idle machine; the load average is printed first.

Usage: tests/python/security_benchmark.py [PATH_TO_BINARY [RUNS [IDLE_SECONDS]]]
"""
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

from security import (KEYSTORE_SCRIPT, build_cyclone_peer, build_fastdds_peer, generate, heads,
                      peer_exchange, start_node, stop)
from two_hosts import run_as_host_a, start_host_b

INSIDE = "UAV_AOI_PLANNER_SECURITY_BENCHMARK_NETNS"
CLUSTERS = 12
PEER_CLUSTERS = 200
PEERS = (("cyclone", "Cyclone DDS"), ("fastdds", "Fast DDS"))


def cpu_seconds(pid):
    total_ns = 0
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/schedstat") as f:
            total_ns += int(f.read().split()[0])
    return total_ns / 1e9


def idle_share(binary, keystore, seconds):
    node = start_node(binary, keystore, tempfile.mkdtemp())
    try:
        time.sleep(5)
        before = cpu_seconds(node.pid)
        time.sleep(seconds)
        return (cpu_seconds(node.pid) - before) / seconds
    finally:
        stop(node)


def start_to_plan(binary, host_b, instance_path, keystore):
    node = start_node(binary, keystore, tempfile.mkdtemp())
    try:
        time.sleep(1)
        started = time.monotonic()
        got, stderr = heads(binary, host_b, instance_path, keystore,
                            "/operator" if keystore else None, 60)
        elapsed = time.monotonic() - started
    finally:
        stop(node)
    if not got:
        raise RuntimeError(f"no plan within 60 s: {stderr[-500:]}")
    return elapsed


def peer_times(peer, kind, host_b, instance, keystore):
    """(matched, report to plan) in seconds for one run of an independent peer."""
    enclave = os.path.join(keystore, "enclaves", "operator") if keystore else None
    code, _, output = peer_exchange(peer, kind, host_b, instance, keystore, enclave, 60)
    matched = re.search(r"matched after ([0-9.]+) s", output)
    to_plan = re.search(r"covering plan ([0-9.]+) s after", output)
    if code != 0 or not matched or not to_plan:
        raise RuntimeError(f"{kind}: exit {code}: {output[-500:]}")
    return float(matched.group(1)), float(to_plan.group(1))


def describe(values, unit, scale=1.0):
    values = [v * scale for v in values]
    return (f"median {statistics.median(values):.3f} {unit} "
            f"(range {min(values):.3f}-{max(values):.3f}, {len(values)} runs)")


def main():
    binary = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "target/release/uav-aoi-planner")
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    idle_seconds = float(sys.argv[3]) if len(sys.argv) > 3 else 20
    work = tempfile.mkdtemp()
    keystore = os.path.join(work, "keystore")
    subprocess.run(["bash", KEYSTORE_SCRIPT, keystore], check=True, stdout=subprocess.DEVNULL)
    instance_path, _ = generate(binary, os.path.join(work, "instance.json"), CLUSTERS)
    _, peer_instance = generate(binary, os.path.join(work, "peer_instance.json"), PEER_CLUSTERS)
    peer = {"binary": binary, "cyclone": build_cyclone_peer(work),
            "fastdds": build_fastdds_peer(work)}
    with open("/proc/loadavg") as f:
        print(f"load average: {' '.join(f.read().split()[:3])}", flush=True)
    host_b = start_host_b(3600)
    medians = {}
    try:
        for mode, store in (("plain", None), ("secured", keystore)):
            times = [start_to_plan(binary, str(host_b.pid), instance_path, store)
                     for _ in range(runs)]
            idle = [idle_share(binary, store, idle_seconds) for _ in range(max(1, runs // 2))]
            medians[mode] = (statistics.median(times), statistics.median(idle))
            print(f"{mode}: start to plan {describe(times, 's')}; node CPU while idle "
                  f"{describe(idle, '% of a core', 100)}", flush=True)
            for kind, name in PEERS:
                measured = [peer_times(peer, kind, str(host_b.pid), peer_instance, store)
                            for _ in range(runs)]
                matched, to_plan = ([m[i] for m in measured] for i in (0, 1))
                medians[mode, kind] = statistics.median(to_plan)
                print(f"{mode}, {name}, {PEER_CLUSTERS} clusters: matched {describe(matched, 's')}; "
                      f"report to plan {describe(to_plan, 's')}", flush=True)
    finally:
        host_b.kill()
        host_b.wait()
    (plain_time, plain_idle), (secure_time, secure_idle) = medians["plain"], medians["secured"]
    print(f"secured / plain: start to plan {secure_time / plain_time:.2f}x "
          f"(+{secure_time - plain_time:.3f} s), node CPU while idle {secure_idle / plain_idle:.2f}x")
    for kind, name in PEERS:
        plain, secured = medians["plain", kind], medians["secured", kind]
        print(f"secured / plain, {name}: report to plan {secured / plain:.2f}x "
              f"(+{secured - plain:.3f} s)")
    return 0


if __name__ == "__main__":
    run_as_host_a(INSIDE, __file__, main)
