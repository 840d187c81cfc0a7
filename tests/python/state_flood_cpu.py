#!/usr/bin/env python3
"""Benchmark, not run by CI: the node's CPU while a UAV sends `UavState` at 100 Hz.

Inside a network namespace whose only interface is loopback (the script re-runs itself under
`unshare -rn`), Eclipse Cyclone DDS sends 12 cluster reports, then states that only move (no
cluster collected) at 100 Hz. The node runs twice in the same run, with
`state_position_period_s` 1.0 (the default: a state that only moved is written at most once a
second) and 0.0 (every state written at once, as before that parameter). For each: the node's
CPU over the flood (utime + stime from /proc/<pid>/stat, as a share of one core) and the world
state writes it made (`/diagnostics`, `world_state`).

Usage: tests/python/state_flood_cpu.py [PATH_TO_BINARY] [SECONDS]   (default 60 s)
Needs: the test environment's cyclonedds (tests/python/requirements.txt)
"""
import math
import os
import subprocess
import sys
import tempfile
import time

import loopback  # noqa: E402 (the folder of this script is on the path)

loopback.reenter(__file__)

os.environ["CYCLONEDDS_URI"] = (
    "<CycloneDDS><Domain id='any'><General><Interfaces><NetworkInterface name='lo'/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<Peers><Peer address='127.0.0.1'/></Peers></Discovery></Domain></CycloneDDS>"
)

from cyclonedds.core import Qos, Policy  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402
from ros_types import ClusterReport, DiagnosticArray, Header, Point, Time, UavState  # noqa: E402

TICKS_PER_S = os.sysconf("SC_CLK_TCK")


def cpu_s(pid):
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS_PER_S


def qos(depth):
    return Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile,
               Policy.History.KeepLast(depth))


def writes(diagnostics, wait_s=3.0):
    """The node's world state writes, from its newest /diagnostics."""
    deadline = time.time() + wait_s
    newest = None
    while time.time() < deadline:
        for sample in diagnostics.take(N=20):
            values = {kv.key: kv.value for kv in sample.status[0].values}
            newest = values.get("world_state", newest)
        time.sleep(0.1)
    return int(newest.split()[0]) if newest and newest[0].isdigit() else None


def flood(binary, period_s, seconds):
    participant = DomainParticipant()
    reports = DataWriter(participant, Topic(participant, "rt/uav/cluster_reports", ClusterReport), qos(100))
    states = DataWriter(participant, Topic(participant, "rt/uav/uav_state", UavState), qos(1))
    diagnostics = DataReader(participant, Topic(participant, "rt/diagnostics", DiagnosticArray), qos(10))
    with tempfile.TemporaryDirectory() as log_dir:
        node = subprocess.Popen(
            [binary, "node", "--ros-args", "-p", f"log_dir:={log_dir}", "-p", "strategy:=ls",
             "-p", f"state_position_period_s:={period_s}"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            time.sleep(3.0)
            for i in range(12):
                reports.write(ClusterReport(Header(Time(0, 0), "map"), i, Point(300.0 * i - 1800.0, 900.0, 0.0), 10, 0))
            time.sleep(3.0)
            before_writes = writes(diagnostics)
            before_cpu = cpu_s(node.pid)
            start = time.monotonic()
            sent = 0
            while time.monotonic() - start < seconds:
                stamp = Time(1 + sent // 100, (sent % 100) * 10_000_000)
                states.write(UavState(Header(stamp, "map"), Point(sent * 0.01, 0.0, 0.0), [], 0, 0.0, 0.0, math.nan))
                sent += 1
                time.sleep(max(0.0, start + sent / 100.0 - time.monotonic()))
            elapsed = time.monotonic() - start
            cpu = cpu_s(node.pid) - before_cpu
            after_writes = writes(diagnostics)
        finally:
            node.terminate()
            node.wait(timeout=20)
    return sent, elapsed, cpu, (after_writes or 0) - (before_writes or 0)


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/uav-aoi-planner"
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 60.0
    for period_s in (1.0, 0.0):
        sent, elapsed, cpu, wrote = flood(binary, period_s, seconds)
        print(f"state_position_period_s {period_s}: {sent} states in {elapsed:.1f} s, "
              f"node CPU {100.0 * cpu / elapsed:.2f} % of a core, {wrote} world state writes")


if __name__ == "__main__":
    main()
