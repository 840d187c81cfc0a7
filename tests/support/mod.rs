//! Shared by the tests that start DDS participants: they run only inside a network namespace
//! whose one interface is loopback, so no DDS traffic can leave the machine.

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use uav_aoi_planner::interfaces::messages::{DiagnosticArray, DiagnosticStatus};

/// Set in the environment of a test re-run inside the namespace.
const INSIDE: &str = "UAV_AOI_PLANNER_LOOPBACK_NETNS";
/// Inside a namespace made by `in_loopback_namespace_with_tmpfs`: where the tmpfs is mounted.
const TMPFS: &str = "UAV_AOI_PLANNER_TEST_TMPFS";

/// Returns true when the caller is inside a loopback-only namespace and should run its body.
/// Otherwise re-runs the test `name` of this test binary under `unshare -rn` (with loopback up
/// and multicast routed to it), asserts that it passed, and returns false.
pub fn in_loopback_namespace(name: &str) -> bool {
    rerun_inside(name, "-rn", "", &[])
}

/// Like `in_loopback_namespace`, with a private mount namespace in which a tmpfs of
/// `size_kib` KiB is mounted on a fresh folder; inside, `tmpfs_folder` returns it.
#[allow(dead_code)] // used by some of the test binaries that include this module
pub fn in_loopback_namespace_with_tmpfs(name: &str, size_kib: u32) -> bool {
    if std::env::var_os(INSIDE).is_some() {
        return true;
    }
    let folder = tempfile::tempdir().expect("a temporary folder");
    let mount = format!(
        "mount -t tmpfs -o size={size_kib}k tmpfs '{}' && ",
        folder.path().display()
    );
    rerun_inside(name, "-rnm", &mount, &[(TMPFS, folder.path().into())])
}

/// The tmpfs of `in_loopback_namespace_with_tmpfs`.
#[allow(dead_code)]
pub fn tmpfs_folder() -> PathBuf {
    std::env::var_os(TMPFS)
        .expect("inside in_loopback_namespace_with_tmpfs")
        .into()
}

/// Re-runs test `name` under `unshare <flags>`, after the shell commands `setup`.
fn rerun_inside(name: &str, flags: &str, setup: &str, env: &[(&str, PathBuf)]) -> bool {
    if std::env::var_os(INSIDE).is_some() {
        return true;
    }
    let exe = std::env::current_exe().expect("the test binary knows its path");
    let script = format!(
        "{setup}ip link set lo up && ip link set lo multicast on && \
         ip route add 224.0.0.0/4 dev lo && \
         exec '{}' --exact '{name}' --include-ignored --nocapture --test-threads 1",
        exe.display()
    );
    let mut command = Command::new("unshare");
    command
        .args([flags, "sh", "-c", &script])
        .env(INSIDE, "1")
        .env("ROS_LOCALHOST_ONLY", "1");
    for (key, value) in env {
        command.env(key, value);
    }
    let status = command.status().expect("unshare runs (util-linux)");
    assert!(
        status.success(),
        "{name} failed inside the loopback namespace"
    );
    false
}

/// The newest diagnostics status waiting that satisfies `wanted` (given the status and its
/// values by key), waiting up to 20 s for one.
#[allow(dead_code)] // used by some of the test binaries that include this module
pub fn diagnostics_where(
    subscription: &ros2_client::Subscription<DiagnosticArray>,
    wanted: impl Fn(&DiagnosticStatus, &std::collections::HashMap<String, String>) -> bool,
) -> DiagnosticStatus {
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        let mut newest = None;
        while let Ok(Some((array, _))) = subscription.take() {
            for status in array.status {
                let values = (status.values.iter())
                    .map(|kv| (kv.key.clone(), kv.value.clone()))
                    .collect();
                if wanted(&status, &values) {
                    newest = Some(status);
                }
            }
        }
        if let Some(status) = newest {
            return status;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    panic!("no matching diagnostics within 20 s");
}
