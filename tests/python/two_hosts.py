"""Two hosts on one machine for the DDS tests (discovery.py, security.py): the caller's network
namespace is host A (192.0.2.1; the scripts re-run themselves under `unshare -rn`), host B
(192.0.2.2) a namespace of its own held open by a sleeping process, joined by a veth pair
(veth0 in A, veth1 in B). The addresses are a documentation range assigned inside the
namespaces only, and multicast is routed over the link: no traffic leaves them.
"""
import os
import subprocess
import sys
import time

HOST_A, HOST_B = "192.0.2.1", "192.0.2.2"


def enter(host_b, command):
    """`command` run in host B (`host_b`: the pid holding its namespace, as a string)."""
    return ["nsenter", f"--net=/proc/{host_b}/ns/net", *command]


def start_host_b(seconds):
    """Makes host B and the link; returns the process holding B's namespace (kill it to end)."""
    holder = subprocess.Popen(["unshare", "-n", "sleep", str(seconds)])
    time.sleep(0.2)
    b = str(holder.pid)
    for command in [
        ["ip", "link", "set", "lo", "up"],
        ["ip", "link", "add", "veth0", "type", "veth", "peer", "name", "veth1"],
        ["ip", "link", "set", "veth1", "netns", b],
        ["ip", "addr", "add", f"{HOST_A}/24", "dev", "veth0"],
        ["ip", "link", "set", "veth0", "up"],
        enter(b, ["ip", "link", "set", "lo", "up"]),
        enter(b, ["ip", "addr", "add", f"{HOST_B}/24", "dev", "veth1"]),
        enter(b, ["ip", "link", "set", "veth1", "up"]),
        # Multicast, where it is on, goes over the link.
        ["ip", "route", "add", "224.0.0.0/4", "dev", "veth0"],
        enter(b, ["ip", "route", "add", "224.0.0.0/4", "dev", "veth1"]),
    ]:
        subprocess.run(command, check=True)
    return holder


def summary(results):
    """Prints the count of passed and failed checks; the exit status for them."""
    passed = sum(results)
    print(f"{passed} passed, {len(results) - passed} failed")
    return 0 if all(results) else 1


def run_as_host_a(inside, script, main):
    """Runs `main` in host A: re-runs `script` under `unshare -rn` (a namespace with only `lo`,
    where it may make host B) unless the variable `inside` says this already is it."""
    if os.environ.get(inside) is None:
        env = dict(os.environ, **{inside: "1"})
        sys.exit(subprocess.call(["unshare", "-rn", sys.executable, script, *sys.argv[1:]], env=env))
    sys.exit(main())
