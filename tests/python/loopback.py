"""A network namespace whose only interface is loopback, for the DDS checks that run on one
host (interop.py, state_flood_cpu.py): the calling script re-runs itself inside one, with
multicast routed to `lo`, so no DDS traffic can leave the machine.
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
