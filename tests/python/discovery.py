#!/usr/bin/env python3
"""Discovery on real networks: the node and a Cyclone DDS peer on two hosts.

Two network namespaces joined by a veth pair play the two hosts (192.0.2.1 and 192.0.2.2, a
documentation range, assigned inside the namespaces only: no traffic leaves them). The script
re-runs itself under `unshare -rn` (host A, where the node runs), makes host B with `unshare -n`
and runs the Cyclone DDS peer there (this script again, with --peer). Cases:

1. multicast off on the link, the node given ROS_STATIC_PEERS=192.0.2.2, the peer given no
   peer list: they discover each other and the peer gets a plan for its reports;
2. the control: multicast off, no peer list: no plan reaches the peer;
3. multicast on, ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, no peer list on either side: a plan;
4. multicast on, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: no plan reaches the peer.

Usage: tests/python/discovery.py [PATH_TO_BINARY]   (default target/release/uav-aoi-planner)
Needs: pip install cyclonedds
"""
import os
import subprocess
import sys
import tempfile
import time

from two_hosts import run_as_host_a, summary, HOST_B, enter, start_host_b

INSIDE = "UAV_AOI_PLANNER_DISCOVERY_NETNS"
HEADS = {3: (1000.0, 0.0, 10), 8: (1000.0, 1000.0, 20), 5: (0.0, 1000.0, 30)}


def peer(multicast, seconds):
    """Host B: report HEADS until a plan covers them or `seconds` pass; exit 0 with a plan."""
    os.environ["CYCLONEDDS_URI"] = (
        "<CycloneDDS><Domain id='any'><General><Interfaces><NetworkInterface name='veth1'/>"
        f"</Interfaces><AllowMulticast>{'true' if multicast else 'false'}</AllowMulticast>"
        "</General><Discovery><ParticipantIndex>auto</ParticipantIndex></Discovery></Domain>"
        "</CycloneDDS>"
    )
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
    from ros_types import ClusterReport, Header, Plan, Point, Time

    participant = DomainParticipant(0)
    reliable = Policy.Reliability.Reliable(duration(seconds=1))
    writer = DataWriter(participant, Topic(participant, "rt/uav/cluster_reports", ClusterReport),
                        Qos(reliable, Policy.Durability.Volatile, Policy.History.KeepLast(10)))
    reader = DataReader(participant, Topic(participant, "rt/uav/plan", Plan),
                        Qos(reliable, Policy.Durability.TransientLocal, Policy.History.KeepLast(1)))
    deadline = time.time() + seconds
    while time.time() < deadline:
        for cluster_id, (x, y, n) in HEADS.items():
            writer.write(ClusterReport(Header(Time(0, 0), "map"), cluster_id, Point(x, y, 0.0), n, 0))
        time.sleep(0.5)
        for plan in reader.take(N=10):
            if sorted(w.cluster_id for w in plan.waypoints) == sorted(HEADS):
                print(f"peer: plan {plan.plan_seq} covers the reports", flush=True)
                return 0
    print("peer: no plan", flush=True)
    return 1


def run_case(binary, host_b, name, multicast, env, expect_plan):
    link = "on" if multicast else "off"
    for device, ns in (("veth0", None), ("veth1", host_b)):
        command = ["ip", "link", "set", device, "multicast", link]
        subprocess.run(command if ns is None else enter(ns, command), check=True)
    log_dir = tempfile.mkdtemp()
    node = subprocess.Popen(
        [binary, "node", "--ros-args", "-p", f"log_dir:={log_dir}", "-p", "strategy:=exact"],
        env=dict(os.environ, **env), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        seconds = 30 if expect_plan else 8
        got = subprocess.run(
            enter(host_b, [sys.executable, __file__, "--peer", link, str(seconds)]),
            capture_output=True, text=True).returncode == 0
    finally:
        node.terminate()
        node.wait(timeout=20)
    ok = got == expect_plan
    print(f"{'ok' if ok else 'FAILED'}: {name}: {'a plan' if got else 'no plan'} at the peer")
    return ok



def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/uav-aoi-planner"
    binary = os.path.abspath(binary)
    host_b = start_host_b(600)
    b = str(host_b.pid)
    try:
        base = {k: v for k, v in os.environ.items() if not k.startswith("ROS_")}
        os.environ.clear()
        os.environ.update(base)
        results = [
            run_case(binary, b, "multicast off, ROS_STATIC_PEERS on the node", False,
                     {"ROS_STATIC_PEERS": HOST_B}, True),
            # The control: without the peer list nothing crosses a link without multicast.
            run_case(binary, b, "multicast off, no static peers", False, {}, False),
            run_case(binary, b, "multicast on, ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET", True,
                     {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, True),
            run_case(binary, b, "multicast on, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST", True,
                     {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}, False),
        ]
    finally:
        host_b.kill()
        host_b.wait()
    return summary(results)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--peer":
        sys.exit(peer(sys.argv[2] == "on", float(sys.argv[3])))
    run_as_host_a(INSIDE, __file__, main)
