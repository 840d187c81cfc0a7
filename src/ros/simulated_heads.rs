//! A stand-in for the ground network: publishes one ClusterReport per cluster of an instance
//! and prints the plans the node answers with. Used by the demo launch script.

use std::time::{Duration, Instant};

use ros2_client::{Context, NodeName, NodeOptions};

use super::error::{dds_error, NodeError};
use super::node::participant;
use super::security::Security;
use super::topics::{self, DdsTopic};
use crate::instance::Instance;
use crate::interfaces::messages::{ClusterReport, Plan};

/// Publishes `instance`'s clusters to `namespace/cluster_reports` until a final plan (not an
/// anytime plan flagged `improving`) that covers them arrives on `namespace/plan`, and returns
/// that plan; `None` if none came within `timeout`.
/// The participant is secured as `security` says.
pub fn report_and_wait(
    instance: &Instance,
    namespace: &str,
    frame_id: &str,
    timeout: Duration,
    security: &Security,
) -> Result<Option<Plan>, NodeError> {
    let context = Context::from_domain_participant(participant(security)?).map_err(dds_error)?;
    let node_name = NodeName::new("/simulated", "cluster_heads")
        .map_err(|e| NodeError::Name(format!("{e:?}")))?;
    let mut node = context
        .new_node(node_name, NodeOptions::new())
        .map_err(dds_error)?;
    let reports_topic = topics::CLUSTER_REPORTS.create(&node, namespace)?;
    let plan_topic = topics::PLAN.create(&node, namespace)?;
    let reports = node
        .create_publisher::<ClusterReport>(&reports_topic, None)
        .map_err(dds_error)?;
    let plans = node
        .create_subscription::<Plan>(&plan_topic, None)
        .map_err(dds_error)?;
    let wanted: Vec<u32> = instance.clusters.iter().map(|c| c.id).collect();
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        // Reports sent before discovery completes are lost, so keep reporting until answered.
        for cluster in &instance.clusters {
            reports
                .publish(ClusterReport::upsert(cluster, frame_id))
                .map_err(dds_error)?;
        }
        let answered_by = Instant::now() + Duration::from_millis(500);
        while Instant::now() < answered_by {
            while let Ok(Some((plan, _))) = plans.take() {
                let mut ids: Vec<u32> = plan.waypoints.iter().map(|w| w.cluster_id).collect();
                ids.sort_unstable();
                let mut expected = wanted.clone();
                expected.sort_unstable();
                if ids == expected && !plan.improving {
                    return Ok(Some(plan));
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
    Ok(None)
}
