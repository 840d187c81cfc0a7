//! The QoS of the node's topics, shared by the node and every peer of it in this repository.

use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::QosProfile;

/// Reports the node's reader buffers between two turns of its loop.
pub const REPORTS_DEPTH: usize = 100;

/// `cluster_reports`: reliable, volatile, keep last `REPORTS_DEPTH` (accepts `ros2 topic pub`'s
/// reliable, volatile, keep last 10).
pub fn cluster_reports() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast {
            depth: REPORTS_DEPTH,
        })
}

/// `plan`, `plan_path`, `plan_markers`: reliable, transient local, depth 1, so a late joiner
/// gets the current plan.
pub fn latched() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}
