#!/usr/bin/env python3
"""Independent peers for the ROS 2 node, run by CI after `cargo test`.

Inside a network namespace whose only interface is loopback (the script re-runs itself under
`unshare -rn`), it starts `uav-aoi-planner node`, then:

1. Eclipse Cyclone DDS publishes ClusterReports and reads Plans through the ROS 2 DDS mapping
   (`rt/uav/cluster_reports`, `uav_aoi_planner::msg::dds_::ClusterReport_`), field by field,
   then publishes UavStates and reads the plans of the rest of the mission;
2. SIGINT stops the node, which must leave a complete recording;
3. the recording is decoded by `mcap-ros2-support` and by `rosbags`, and
   `uav-aoi-planner replay` must pass on it;
4. a fleet node (uav1, uav2 in /fleet) gets the worked example's clusters from Cyclone DDS,
   which reads both UAVs' plans and the `fleet_plan` assignment.

Usage: tests/python/interop.py [PATH_TO_BINARY]   (default target/release/uav-aoi-planner)
Needs: pip install cyclonedds mcap mcap-ros2-support rosbags
"""
import glob
import math
import os
import signal
import subprocess
import sys
import tempfile
import time

import loopback  # noqa: E402 (the folder of this script is on the path)
from loopback import check  # noqa: E402

loopback.reenter(__file__)

os.environ["CYCLONEDDS_URI"] = loopback.CYCLONE_ON_LOOPBACK

from cyclonedds.core import Qos, Policy  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402
from ros_types import (  # noqa: E402
    Time,
    Header,
    Point,
    ClusterReport,
    Plan,
    UavState,
    FleetPlan,
    DiagnosticArray,
    Path,
)


HEADS = {3: (1000.0, 0.0, 10), 8: (1000.0, 1000.0, 20), 5: (0.0, 1000.0, 30)}
POISON_ID = 99


def exchange_with_cyclone():
    participant = DomainParticipant(0)
    report_qos = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(10),
    )
    plan_qos = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.TransientLocal,
        Policy.History.KeepLast(1),
    )
    writer = DataWriter(participant, Topic(participant, "rt/uav/cluster_reports", ClusterReport), report_qos)
    reader = DataReader(participant, Topic(participant, "rt/uav/plan", Plan), plan_qos)
    path_reader = DataReader(participant, Topic(participant, "rt/uav/plan_path", Path), plan_qos)
    diagnostics_reader = DataReader(
        participant, Topic(participant, "rt/diagnostics", DiagnosticArray), report_qos)
    deadline = time.time() + 30
    plan = None
    while time.time() < deadline:
        # A poison report (finite, far outside the map) first: it must be dropped, not stop planning.
        writer.write(ClusterReport(Header(Time(0, 0), "map"), POISON_ID, Point(1e200, 0.0, 0.0), 5, 0))
        for cluster_id, (x, y, n) in HEADS.items():
            writer.write(ClusterReport(Header(Time(0, 0), "map"), cluster_id, Point(x, y, 0.0), n, 0))
        time.sleep(0.5)
        for sample in reader.take(N=10):
            plan = sample
        if plan is not None and len(plan.waypoints) == len(HEADS):
            break
    check(plan is not None and len(plan.waypoints) == len(HEADS), "Cyclone DDS receives a plan for its reports")
    check(plan.status == 0 and plan.strategy == "exact", "plan status OK from strategy exact")
    check(sorted(w.cluster_id for w in plan.waypoints) == sorted(HEADS), "every cluster exactly once")
    check([w.node_count for w in plan.waypoints] == [HEADS[w.cluster_id][2] for w in plan.waypoints],
          "node counts carried byte-exact")
    check([w.cluster_id for w in plan.waypoints] == [3, 8, 5], "the optimum of the spec's worked example")
    check(abs(plan.total_aoi - 6021.5404) < 1e-3, f"total AoI {plan.total_aoi:.4f} s (spec: 6021.53)")
    check(plan.header.frame_id == "map" and plan.start.z == 100.0, "header frame and flight height")
    path = None
    while time.time() < deadline and (path is None or len(path.poses) != len(HEADS) + 2):
        for sample in path_reader.take(N=10):
            path = sample
        time.sleep(0.05)
    check(path is not None and [p.pose.position.x for p in path.poses[1:-1]] == [w.position.x for w in plan.waypoints],
          "nav_msgs/Path on plan_path follows the plan")
    health = None
    while time.time() < deadline and health is None:
        for sample in diagnostics_reader.take(N=10):
            values = {kv.key: kv.value for kv in sample.status[0].values}
            if int(values.get("reports_dropped", "0")) >= 1:
                health = (sample.status[0], values)
        time.sleep(0.1)
    check(health is not None, "/diagnostics counts the dropped poison report")
    status, values = health
    check(status.level == 0 and values["planner"] == "alive" and values["recorder"] == "recording",
          f"/diagnostics: OK, planner alive, recording ({status.message})")
    check_missions_in_progress(participant, reader, deadline)
    return plan


def plan_answering(reader, writer, state, wanted, deadline):
    """Publishes `state` until a plan planned from it (by stamp) satisfies `wanted`."""
    while time.time() < deadline:
        writer.write(state)
        time.sleep(0.3)
        for sample in reader.take(N=10):
            if sample.uav_state_seq != 0 and sample.uav_state_stamp == state.header.stamp and wanted(sample):
                return sample
    return None


def check_missions_in_progress(participant, reader, deadline):
    state_qos = Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.Volatile,
        Policy.History.KeepLast(1),
    )
    writer = DataWriter(participant, Topic(participant, "rt/uav/uav_state", UavState), state_qos)
    # The spec's mission in progress: at (1500, 500) with 15 packets aged 3000 s in all.
    state = UavState(Header(Time(1, 0), "map"), Point(1500.0, 500.0, 0.0), [], 15, 3000.0, 400.0, math.nan)
    plan = plan_answering(reader, writer, state, lambda p: len(p.waypoints) == len(HEADS), deadline)
    check(plan is not None, "a UavState from Cyclone DDS replans")
    check([w.cluster_id for w in plan.waypoints] == [3, 8, 5] and abs(plan.total_aoi - 11994.2246) < 1e-3,
          f"mid-mission optimum {plan.total_aoi:.4f} s (spec: 11994.20)")
    check((plan.departure.x, plan.departure.y) == (1500.0, 500.0), "the plan departs from the UAV's position")
    collected = UavState(Header(Time(2, 0), "map"), Point(1000.0, 0.0, 0.0), [3], 25, 3500.0, 500.0, math.nan)
    plan = plan_answering(reader, writer, collected, lambda p: True, deadline)
    check(plan is not None and sorted(w.cluster_id for w in plan.waypoints) == [5, 8],
          "a collected cluster is not planned again")
    # Landed and emptied: a new mission from the base plans every cluster again.
    landed = UavState(Header(Time(3, 0), "map"), Point(0.0, 0.0, 0.0), [], 0, 0.0, 0.0, math.nan)
    plan = plan_answering(reader, writer, landed, lambda p: len(p.waypoints) == len(HEADS), deadline)
    check(plan is not None and abs(plan.total_aoi - 6021.5404) < 1e-3, "a new mission from the base")


def check_recording(binary, log_dir, received):
    files = glob.glob(os.path.join(log_dir, "*", "*.mcap"))
    check(len(files) == 1, f"one recording file: {files}")
    folder = os.path.dirname(files[0])
    check(os.path.exists(os.path.join(folder, "metadata.yaml")), "metadata.yaml beside it")

    from mcap_ros2.reader import read_ros2_messages
    decoded = {}
    for message in read_ros2_messages(files[0]):
        decoded.setdefault(message.channel.topic, []).append(message.ros_msg)
    check(len(decoded.get("/uav/cluster_reports", [])) >= len(HEADS), "mcap-ros2-support decodes the reports")
    plans = decoded.get("/uav/plan", [])
    check(plans and len(plans[-1].waypoints) == len(HEADS), "mcap-ros2-support decodes the plans")
    states = decoded.get("/uav/uav_state", [])
    check(len(states) >= 3 and states[0].packets_on_board == 15, "mcap-ros2-support decodes the UAV states")
    logged = next(p for p in plans if p.plan_seq == received.plan_seq)
    same = (
        logged.total_aoi == received.total_aoi
        and logged.energy == received.energy
        and [(w.cluster_id, w.position.x, w.position.y, w.hover_duration.nanosec, w.node_count)
             for w in logged.waypoints]
        == [(w.cluster_id, w.position.x, w.position.y, w.hover_duration.nanosec, w.node_count)
            for w in received.waypoints]
    )
    check(same, "the plan Cyclone received equals, field for field, the one in the recording")

    from pathlib import Path
    from rosbags.highlevel import AnyReader
    with AnyReader([Path(folder)]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        check(topics.get("/uav/plan") == "uav_aoi_planner/msg/Plan", f"rosbags sees the topics: {topics}")
        count = 0
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            count += 1
            if connection.topic == "/uav/plan":
                last_plan = msg
            if connection.topic == "/uav/plan_markers":
                last_markers = msg
        check(count >= len(HEADS) + 1 and len(last_plan.waypoints) == len(HEADS), "rosbags decodes every message")
        check(len(last_markers.markers) == 1 + len(HEADS) + 2, "markers: clear, one disk per cluster, points, route")

    replay = subprocess.run([binary, "replay", files[0]], capture_output=True, text=True)
    print(replay.stdout.strip())
    check(replay.returncode == 0, "replay of the node's own recording passes")


def exchange_with_fleet_node():
    """A fleet node for uav1 and uav2 in /fleet: Cyclone reports the worked example's clusters
    and reads both UAVs' plans and the assignment."""
    participant = DomainParticipant(0)
    qos = lambda durability: Qos(  # noqa: E731
        Policy.Reliability.Reliable(duration(seconds=1)), durability, Policy.History.KeepLast(10))
    writer = DataWriter(participant, Topic(participant, "rt/fleet/cluster_reports", ClusterReport),
                        qos(Policy.Durability.Volatile))
    readers = {uav: DataReader(participant, Topic(participant, f"rt/{uav}/plan", Plan),
                               qos(Policy.Durability.TransientLocal)) for uav in ("uav1", "uav2")}
    summary_reader = DataReader(participant, Topic(participant, "rt/fleet/fleet_plan", FleetPlan),
                                qos(Policy.Durability.TransientLocal))
    deadline = time.time() + 30
    plans, summary = {}, None
    while time.time() < deadline:
        for cluster_id, (x, y, n) in HEADS.items():
            writer.write(ClusterReport(Header(Time(0, 0), "map"), cluster_id, Point(x, y, 0.0), n, 0))
        time.sleep(0.5)
        for uav, reader in readers.items():
            for sample in reader.take(N=10):
                plans[uav] = sample
        for sample in summary_reader.take(N=10):
            summary = sample
        covered = sorted(w.cluster_id for p in plans.values() for w in p.waypoints)
        if covered == sorted(HEADS) and summary is not None and len(set(p.plan_seq for p in plans.values())) == 1 \
                and summary.plan_seq == plans["uav1"].plan_seq:
            break
    covered = sorted(w.cluster_id for p in plans.values() for w in p.waypoints)
    check(covered == sorted(HEADS), f"the fleet's plans visit every cluster exactly once: {covered}")
    check(summary is not None and [a.uav for a in summary.assignments] == ["uav1", "uav2"],
          "Cyclone DDS reads the fleet_plan assignment")
    for a in summary.assignments:
        check(a.cluster_ids == [w.cluster_id for w in plans[a.uav].waypoints],
              f"{a.uav}: the assignment matches its plan ({a.cluster_ids})")
    total = sum(p.total_aoi for p in plans.values())
    check(abs(summary.total_aoi - total) < 1e-6 and abs(total - 4541.73) < 0.05,
          f"fleet total AoI {total:.2f} s (spec's worked example, two UAVs: 4541.71)")


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/uav-aoi-planner"
    with tempfile.TemporaryDirectory() as log_dir:
        node = subprocess.Popen(
            [binary, "node", "--ros-args", "-p", f"log_dir:={log_dir}", "-p", "strategy:=exact",
             "-p", "replan_debounce_ms:=50"],
            env=dict(os.environ, ROS_LOCALHOST_ONLY="1"),
        )
        try:
            received = exchange_with_cyclone()
        finally:
            node.send_signal(signal.SIGINT)
            code = node.wait(timeout=20)
        check(code == 0, "the node exits cleanly on SIGINT")
        check_recording(binary, log_dir, received)
        fleet_node = subprocess.Popen(
            [binary, "node", "--ros-args", "-r", "__ns:=/fleet", "-p", "fleet:=[uav1, uav2]",
             "-p", "strategy:=exact", "-p", "replan_debounce_ms:=50", "-p", "log_enabled:=false",
             "-p", "state_enabled:=false"],
            env=dict(os.environ, ROS_LOCALHOST_ONLY="1"),
        )
        try:
            exchange_with_fleet_node()
        finally:
            fleet_node.send_signal(signal.SIGINT)
            code = fleet_node.wait(timeout=20)
        check(code == 0, "the fleet node exits cleanly on SIGINT")
    print("interop: all checks passed")


main()
