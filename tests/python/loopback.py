"""A network namespace whose only interface is loopback, for the DDS checks that run on one
host (interop.py, cyclone_services.py, state_flood_cpu.py): the calling script re-runs itself
inside one, with multicast routed to `lo`, so no DDS traffic can leave the machine; Cyclone
DDS's configuration for it, and the checks' one way to say ok or fail.
"""
import os
import subprocess
import sys

INSIDE = "UAV_AOI_PLANNER_LOOPBACK_NETNS"


def reenter(script):
    """Unless this already is the namespace, re-runs `script` (with this interpreter, the
    test's virtual environment, and the same arguments) inside a new one and exits with its
    status."""
    if os.environ.get(INSIDE) is not None:
        return
    command = (
        "ip link set lo up && ip link set lo multicast on && "
        f"ip route add 224.0.0.0/4 dev lo && exec '{sys.executable}' \"$0\" \"$@\""
    )
    env = dict(os.environ, **{INSIDE: "1"})
    sys.exit(subprocess.call(["unshare", "-rn", "sh", "-c", command, script, *sys.argv[1:]], env=env))


# Cyclone DDS on loopback only, unicast discovery to 127.0.0.1 (no multicast needed): set as
# CYCLONEDDS_URI before cyclonedds is imported.
CYCLONE_ON_LOOPBACK = (
    "<CycloneDDS><Domain id='any'><General><Interfaces><NetworkInterface name='lo'/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<Peers><Peer address='127.0.0.1'/></Peers></Discovery></Domain></CycloneDDS>"
)


def check(condition, message):
    """Says `ok: message`, or `FAIL: message` on stderr and exits with status 1."""
    if not condition:
        print(f"FAIL: {message}", file=sys.stderr)
        sys.exit(1)
    print(f"ok: {message}")
