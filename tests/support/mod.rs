//! Shared by the tests that start DDS participants: they run only inside a network namespace
//! whose one interface is loopback, so no DDS traffic can leave the machine.

use std::process::Command;

/// Set in the environment of a test re-run inside the namespace.
const INSIDE: &str = "UAV_AOI_PLANNER_LOOPBACK_NETNS";

/// Returns true when the caller is inside a loopback-only namespace and should run its body.
/// Otherwise re-runs the test `name` of this test binary under `unshare -rn` (with loopback up
/// and multicast routed to it), asserts that it passed, and returns false.
pub fn in_loopback_namespace(name: &str) -> bool {
    if std::env::var_os(INSIDE).is_some() {
        return true;
    }
    let exe = std::env::current_exe().expect("the test binary knows its path");
    let script = format!(
        "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && \
         exec '{}' --exact '{name}' --nocapture --test-threads 1",
        exe.display()
    );
    let status = Command::new("unshare")
        .args(["-rn", "sh", "-c", &script])
        .env(INSIDE, "1")
        .env("ROS_LOCALHOST_ONLY", "1")
        .status()
        .expect("unshare runs (util-linux)");
    assert!(
        status.success(),
        "{name} failed inside the loopback namespace"
    );
    false
}
