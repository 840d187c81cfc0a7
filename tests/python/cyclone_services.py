#!/usr/bin/env python3
"""The node's services called the way a stock rmw_cyclonedds_cpp client calls them, run by CI.

rmw_cyclonedds_cpp relates a reply to its request with a header in the payload (the client's
64-bit id, then the request's 64-bit sequence number, before the request's fields; the reply
carries the same header back), where rmw_fastrtps uses the sample's metadata. A node started
with `RMW_IMPLEMENTATION=rmw_cyclonedds_cpp` must serve that mapping: this script, in a
loopback-only network namespace, calls `~/clear`, `~/set_parameters`, `~/get_parameters` and
the lifecycle services `~/get_state` and `~/change_state` with Eclipse Cyclone DDS in that layout and checks every reply: its header echoes the request's,
and its contents are the node's answer (a valid value is set and read back, an invalid one is
refused with the reason; the node is deactivated and activated again).

Usage: tests/python/cyclone_services.py [PATH_TO_BINARY]   (default target/release/uav-aoi-planner)
Needs: pip install cyclonedds
"""
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

import loopback  # noqa: E402 (the folder of this script is on the path)
from loopback import check  # noqa: E402

loopback.reenter(__file__)

os.environ["CYCLONEDDS_URI"] = loopback.CYCLONE_ON_LOOPBACK

from cyclonedds.core import Qos, Policy  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import float64, int64, sequence, uint8, uint64  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

NODE = "uav/uav_aoi_planner"  # the node in its default namespace, /uav
CLIENT_ID = 0x0123456789ABCDEF


# Each request and reply begins with rmw_cyclonedds_cpp's header (cdds_request_header_t).
@dataclass
class TriggerRequest(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Request_"):
    client_id: uint64
    sequence_number: int64
    structure_needs_at_least_one_member: uint8


@dataclass
class TriggerReply(IdlStruct, typename="std_srvs::srv::dds_::Trigger_Response_"):
    client_id: uint64
    sequence_number: int64
    success: bool
    message: str


@dataclass
class ParameterValue(IdlStruct, typename="rcl_interfaces::msg::dds_::ParameterValue_"):
    type: uint8
    bool_value: bool
    integer_value: int64
    double_value: float64
    string_value: str
    byte_array_value: sequence[uint8]
    bool_array_value: sequence[bool]
    integer_array_value: sequence[int64]
    double_array_value: sequence[float64]
    string_array_value: sequence[str]


@dataclass
class Parameter(IdlStruct, typename="rcl_interfaces::msg::dds_::Parameter_"):
    name: str
    value: ParameterValue


@dataclass
class SetParametersResult(IdlStruct, typename="rcl_interfaces::msg::dds_::SetParametersResult_"):
    successful: bool
    reason: str


@dataclass
class SetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Request_"):
    client_id: uint64
    sequence_number: int64
    parameters: sequence[Parameter]


@dataclass
class SetParametersReply(IdlStruct, typename="rcl_interfaces::srv::dds_::SetParameters_Response_"):
    client_id: uint64
    sequence_number: int64
    results: sequence[SetParametersResult]


@dataclass
class GetParametersRequest(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Request_"):
    client_id: uint64
    sequence_number: int64
    names: sequence[str]


@dataclass
class GetParametersReply(IdlStruct, typename="rcl_interfaces::srv::dds_::GetParameters_Response_"):
    client_id: uint64
    sequence_number: int64
    values: sequence[ParameterValue]


@dataclass
class LifecycleTransition(IdlStruct, typename="lifecycle_msgs::msg::dds_::Transition_"):
    id: uint8
    label: str


@dataclass
class LifecycleState(IdlStruct, typename="lifecycle_msgs::msg::dds_::State_"):
    id: uint8
    label: str


@dataclass
class ChangeStateRequest(IdlStruct, typename="lifecycle_msgs::srv::dds_::ChangeState_Request_"):
    client_id: uint64
    sequence_number: int64
    transition: LifecycleTransition


@dataclass
class ChangeStateReply(IdlStruct, typename="lifecycle_msgs::srv::dds_::ChangeState_Response_"):
    client_id: uint64
    sequence_number: int64
    success: bool


@dataclass
class GetStateRequest(IdlStruct, typename="lifecycle_msgs::srv::dds_::GetState_Request_"):
    client_id: uint64
    sequence_number: int64
    structure_needs_at_least_one_member: uint8


@dataclass
class GetStateReply(IdlStruct, typename="lifecycle_msgs::srv::dds_::GetState_Response_"):
    client_id: uint64
    sequence_number: int64
    current_state: LifecycleState


def integer(value):
    """An rcl_interfaces ParameterValue holding an integer (PARAMETER_INTEGER = 2)."""
    return ParameterValue(2, False, value, 0.0, "", [], [], [], [], [])


def double(value):
    """An rcl_interfaces ParameterValue holding a double (PARAMETER_DOUBLE = 3)."""
    return ParameterValue(3, False, 0, value, "", [], [], [], [], [])


class CycloneClient:
    """One service's client in rmw_cyclonedds_cpp's layout: `rq/<service>Request`,
    `rr/<service>Reply`, the header in the payload."""

    def __init__(self, participant, service, request_type, reply_type):
        qos = Qos(
            Policy.Reliability.Reliable(duration(seconds=1)),
            Policy.Durability.Volatile,
            Policy.History.KeepLast(10),
        )
        self.writer = DataWriter(participant, Topic(participant, f"rq/{service}Request", request_type), qos)
        self.reader = DataReader(participant, Topic(participant, f"rr/{service}Reply", reply_type), qos)
        self.service = service
        self.sequence_number = 0

    def call(self, make_request, timeout_s=20.0):
        """Sends `make_request(client_id, sequence_number)` until its reply comes (a request
        sent before the node's reader matched is lost: volatile), and returns the reply."""
        deadline = time.time() + timeout_s
        while time.time() < deadline:
            self.sequence_number += 1
            sent = self.sequence_number
            self.writer.write(make_request(CLIENT_ID, sent))
            wait_until = time.time() + 1.0
            while time.time() < wait_until:
                for reply in self.reader.take(N=10):
                    check(reply.client_id == CLIENT_ID,
                          f"{self.service}: the reply carries the client's id back")
                    if reply.sequence_number == sent:
                        return reply
                time.sleep(0.05)
        check(False, f"{self.service}: a reply in Cyclone's mapping within {timeout_s} s")


def main():
    binary = sys.argv[1] if len(sys.argv) > 1 else "target/release/uav-aoi-planner"
    with tempfile.TemporaryDirectory() as state_dir:
        node = subprocess.Popen(
            [binary, "node", "--ros-args", "-p", "strategy:=exact", "-p", "log_enabled:=false",
             "-p", f"state_dir:={state_dir}"],
            env=dict(os.environ, ROS_LOCALHOST_ONLY="1", RMW_IMPLEMENTATION="rmw_cyclonedds_cpp"),
        )
        try:
            participant = DomainParticipant(0)
            clear = CycloneClient(participant, f"{NODE}/clear", TriggerRequest, TriggerReply)
            reply = clear.call(lambda client, seq: TriggerRequest(client, seq, 0))
            check(reply.success and reply.message.startswith("cleared 0 clusters"),
                  f"~/clear answers in Cyclone's mapping: {reply.message!r}")

            set_parameters = CycloneClient(participant, f"{NODE}/set_parameters",
                                           SetParametersRequest, SetParametersReply)
            reply = set_parameters.call(lambda client, seq: SetParametersRequest(client, seq, [
                Parameter("replan_debounce_ms", integer(75)),
                Parameter("speed_mps", double(-1.0)),
            ]))
            check(len(reply.results) == 2, "~/set_parameters: one result per parameter")
            check(reply.results[0].successful, "~/set_parameters: a valid value is taken")
            check(not reply.results[1].successful and "speed_mps" in reply.results[1].reason,
                  f"~/set_parameters: an invalid value is refused by name: {reply.results[1].reason!r}")

            get_parameters = CycloneClient(participant, f"{NODE}/get_parameters",
                                           GetParametersRequest, GetParametersReply)
            reply = get_parameters.call(lambda client, seq: GetParametersRequest(
                client, seq, ["replan_debounce_ms", "speed_mps"]))
            check([v.type for v in reply.values] == [2, 3], "~/get_parameters: the types")
            check(reply.values[0].integer_value == 75, "~/get_parameters: the value just set")
            check(reply.values[1].double_value > 0, "~/get_parameters: the refused value left alone")

            get_state = CycloneClient(participant, f"{NODE}/get_state", GetStateRequest, GetStateReply)
            change_state = CycloneClient(participant, f"{NODE}/change_state",
                                         ChangeStateRequest, ChangeStateReply)

            def state():
                return get_state.call(lambda client, seq: GetStateRequest(client, seq, 0)).current_state

            def change(transition_id, label):
                return change_state.call(lambda client, seq: ChangeStateRequest(
                    client, seq, LifecycleTransition(transition_id, label))).success

            check((state().id, state().label) == (3, "active"), "~/get_state: autostart made it active")
            check(change(0, "deactivate"), "~/change_state: deactivate by its label")
            check(state().label == "inactive", "~/get_state: inactive")
            check(not change(4, ""), "~/change_state: deactivate again is refused")
            check(change(3, ""), "~/change_state: activate by its id")
            check(state().label == "active", "~/get_state: active again")
        finally:
            node.terminate()
            node.wait(timeout=20)
    check(node.returncode == 0, f"the node stops cleanly on SIGTERM (exit {node.returncode})")


if __name__ == "__main__":
    main()
