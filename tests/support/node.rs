//! The node under test: the binary in a process of its own (to be killed, restarted, fed
//! command-line parameters), or `node::run` on a thread of the test (to be given `Params`).

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use uav_aoi_planner::ros::node::{self, NodeError, NodeSetup};
use uav_aoi_planner::ros::security::Security;
use uav_aoi_planner::Params;

/// The binary, `uav-aoi-planner`.
pub const BIN: &str = env!("CARGO_BIN_EXE_uav-aoi-planner");

/// `uav-aoi-planner node` in a process of its own, killed if the test ends before it does.
pub struct NodeProcess(Child);

impl NodeProcess {
    /// The node in `namespace`, recording to `log_dir` (where its state file lies too), with
    /// each of `params` (`name:=value`) as a `-p` ROS argument; its output discarded.
    pub fn start(namespace: &str, log_dir: &Path, params: &[&str]) -> Self {
        let mut command = Command::new(BIN);
        command
            .args(["node", "--ros-args", "-r"])
            .arg(format!("__ns:={namespace}"))
            .arg("-p")
            .arg(format!("log_dir:={}", log_dir.display()));
        for param in params {
            command.args(["-p", param]);
        }
        let child = (command.stdout(Stdio::null()).stderr(Stdio::null()))
            .spawn()
            .expect("the node binary starts");
        Self(child)
    }

    pub fn id(&self) -> u32 {
        self.0.id()
    }

    /// SIGTERM, and asserts that the node finished cleanly (its recording closed).
    pub fn terminate(mut self) {
        let signalled = Command::new("kill")
            .args(["-TERM", &self.id().to_string()])
            .status()
            .expect("kill runs");
        assert!(signalled.success(), "SIGTERM sent to {}", self.id());
        let status = self.0.wait().expect("the node is waited for");
        assert!(
            status.success(),
            "SIGTERM: the node exits cleanly, not {status}"
        );
    }

    /// SIGKILL: the node stops wherever it was.
    pub fn kill(mut self) {
        self.0.kill().expect("the node is killed");
        self.0.wait().expect("the node is waited for");
    }
}

impl Drop for NodeProcess {
    fn drop(&mut self) {
        // After `terminate` or `kill` the process is gone and these fail; that is fine.
        self.0.kill().ok();
        self.0.wait().ok();
    }
}

/// `node::run` on a thread of its own, in `namespace`, named `uav_aoi_planner`.
pub struct InProcessNode {
    shutdown: Arc<AtomicBool>,
    thread: JoinHandle<Result<(), NodeError>>,
}

impl InProcessNode {
    pub fn start(namespace: &str, params: Params) -> Self {
        let shutdown = Arc::new(AtomicBool::new(false));
        let setup = NodeSetup {
            namespace: namespace.into(),
            node_name: "uav_aoi_planner".into(),
            params,
            security: Security::Off,
        };
        let node_shutdown = Arc::clone(&shutdown);
        let thread = std::thread::spawn(move || node::run(setup, node_shutdown));
        Self { shutdown, thread }
    }

    /// Asks the node to stop and returns how its run ended.
    pub fn stop(self) -> Result<(), NodeError> {
        self.shutdown.store(true, Ordering::SeqCst);
        self.thread
            .join()
            .expect("the node's thread does not panic")
    }
}
