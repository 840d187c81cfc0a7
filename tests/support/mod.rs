//! Shared by the tests that start DDS participants: they run only inside a network namespace
//! whose one interface is loopback, so no DDS traffic can leave the machine. The node is
//! started in one place (`node`), talked to by one peer (`peer`), and its recordings read in
//! one place (`recording`).
//!
//! Each test binary includes this module and uses a part of it.
#![allow(dead_code)]

pub mod node;
pub mod peer;
pub mod recording;

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use uav_aoi_planner::interfaces::messages::{DiagnosticArray, DiagnosticStatus};

/// Set in the environment of a test re-run inside the namespace.
const INSIDE: &str = "UAV_AOI_PLANNER_LOOPBACK_NETNS";
/// Inside a namespace made by `in_loopback_namespace_with_tmpfs`: where the tmpfs is mounted.
const TMPFS: &str = "UAV_AOI_PLANNER_TEST_TMPFS";

/// Returns true when the caller is inside a loopback-only namespace and should run its body.
/// Otherwise re-runs the calling test (named by its thread, as libtest names it) of this test
/// binary under `unshare -rn` (with loopback up and multicast routed to it), asserts that it
/// ran and passed, and returns false.
pub fn in_loopback_namespace() -> bool {
    rerun_inside("-rn", "", &[])
}

/// Like `in_loopback_namespace`, with a private mount namespace in which a tmpfs of
/// `size_kib` KiB is mounted on a fresh folder; inside, `tmpfs_folder` returns it.
pub fn in_loopback_namespace_with_tmpfs(size_kib: u32) -> bool {
    if std::env::var_os(INSIDE).is_some() {
        return true;
    }
    let folder = tempfile::tempdir().expect("a temporary folder");
    let mount = format!(
        "mount -t tmpfs -o size={size_kib}k tmpfs '{}' && ",
        folder.path().display()
    );
    rerun_inside("-rnm", &mount, &[(TMPFS, folder.path().into())])
}

/// The tmpfs of `in_loopback_namespace_with_tmpfs`.
pub fn tmpfs_folder() -> PathBuf {
    std::env::var_os(TMPFS)
        .expect("inside in_loopback_namespace_with_tmpfs")
        .into()
}

/// Re-runs the calling test under `unshare <flags>`, after the shell commands `setup`; fails
/// unless exactly that one test ran and passed (a name that matched none would pass silently).
fn rerun_inside(flags: &str, setup: &str, env: &[(&str, PathBuf)]) -> bool {
    if std::env::var_os(INSIDE).is_some() {
        return true;
    }
    let current = std::thread::current();
    let name = current.name().expect("libtest names each test's thread");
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
        .env("ROS_LOCALHOST_ONLY", "1")
        .stderr(Stdio::inherit());
    for (key, value) in env {
        command.env(key, value);
    }
    let output = command.output().expect("unshare runs (util-linux)");
    let said = String::from_utf8_lossy(&output.stdout);
    print!("{said}");
    assert!(
        output.status.success(),
        "{name} failed inside the loopback namespace"
    );
    assert!(
        said.contains("test result: ok. 1 passed"),
        "{name}: not exactly one test ran inside the loopback namespace"
    );
    false
}

/// The newest diagnostics status waiting that satisfies `wanted` (given the status and its
/// values by key), waiting up to 20 s for one.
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
