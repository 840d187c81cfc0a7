//! The ROS 2 node in-process, against a ros2-client peer, on loopback inside a network namespace.

mod support;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::Point2;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{Context, MessageTypeName, Name, NodeName, NodeOptions, QosProfile};
use uav_aoi_planner::evaluation::{evaluate, Visit};
use uav_aoi_planner::instance::{Instance, PlanarPoint};
use uav_aoi_planner::logging::replay;
use uav_aoi_planner::model::Problem;
use uav_aoi_planner::ros::messages::{ClusterReport, Header, Plan, Point};
use uav_aoi_planner::ros::node::{self, NodeSetup};
use uav_aoi_planner::Params;

fn node_params() -> Params {
    Params {
        strategy: "exact".into(),
        replan_debounce_ms: 50,
        log_enabled: false,
        ..Params::default()
    }
}

/// The one `.mcap` file of the one recording under `log_dir`.
fn recorded_file(log_dir: &std::path::Path) -> std::path::PathBuf {
    let folders: Vec<_> = std::fs::read_dir(log_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(folders.len(), 1, "{folders:?}");
    assert!(folders[0].join("metadata.yaml").exists());
    let files: Vec<_> = std::fs::read_dir(&folders[0])
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    files[0].clone()
}

/// A copy of `source` in which every logged plan input has its first cluster moved 300 m, so
/// that replaying it must give other plans.
fn tampered_copy(source: &std::path::Path, target: &std::path::Path) {
    use mcap::records::Record;
    let bytes = std::fs::read(source).unwrap();
    let mut writer = mcap::WriteOptions::new()
        .profile("ros2")
        .create(std::io::BufWriter::new(
            std::fs::File::create(target).unwrap(),
        ))
        .unwrap();
    let mut schemas = std::collections::HashMap::new();
    let mut channels = std::collections::HashMap::new();
    for record in mcap::read::ChunkFlattener::new(&bytes).unwrap() {
        match record.unwrap() {
            Record::Schema { header, data } => {
                let id = writer
                    .add_schema(&header.name, &header.encoding, &data)
                    .unwrap();
                schemas.insert(header.id, id);
            }
            Record::Channel(channel) => {
                let id = writer
                    .add_channel(
                        schemas[&channel.schema_id],
                        &channel.topic,
                        &channel.message_encoding,
                        &channel.metadata,
                    )
                    .unwrap();
                channels.insert(channel.id, id);
            }
            Record::Message { header, data } => {
                let header = mcap::records::MessageHeader {
                    channel_id: channels[&header.channel_id],
                    ..header
                };
                writer.write_to_known_channel(&header, &data).unwrap();
            }
            Record::Metadata(mut metadata) if metadata.name == "uav_aoi_planner/plan_input" => {
                let mut instance: Instance =
                    serde_json::from_str(&metadata.metadata["instance"]).unwrap();
                if let Some(first) = instance.clusters.first_mut() {
                    first.x += 300.0;
                }
                metadata
                    .metadata
                    .insert("instance".into(), serde_json::to_string(&instance).unwrap());
                writer.write_metadata(&metadata).unwrap();
            }
            _ => {}
        }
    }
    writer.finish().unwrap();
}

struct Peer {
    node: ros2_client::Node,
    reports: ros2_client::Publisher<ClusterReport>,
    plans: ros2_client::Subscription<Plan>,
}

fn plan_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

impl Peer {
    fn new(context: &Context, namespace: &str) -> Self {
        let mut node = context
            .new_node(NodeName::new("/test", "peer").unwrap(), NodeOptions::new())
            .unwrap();
        let report_qos = QosProfile::publisher_default()
            .reliability_reliable(WhenFull::DEFAULT)
            .durability(Durability::Volatile)
            .history(History::KeepLast { depth: 100 });
        let reports_topic = node
            .create_topic(
                &Name::new(namespace, "cluster_reports").unwrap(),
                MessageTypeName::new("uav_aoi_planner", "ClusterReport"),
                &report_qos,
            )
            .unwrap();
        let reports = node
            .create_publisher(&reports_topic, Some(report_qos))
            .unwrap();
        let plans = Self::subscribe_plans(&mut node, namespace);
        Self {
            node,
            reports,
            plans,
        }
    }

    fn subscribe_plans(
        node: &mut ros2_client::Node,
        namespace: &str,
    ) -> ros2_client::Subscription<Plan> {
        let topic = node
            .create_topic(
                &Name::new(namespace, "plan").unwrap(),
                MessageTypeName::new("uav_aoi_planner", "Plan"),
                &plan_qos(),
            )
            .unwrap();
        node.create_subscription(&topic, Some(plan_qos())).unwrap()
    }

    fn send(&self, cluster_id: u32, x: f64, y: f64, node_count: u32, action: u8) {
        let report = ClusterReport {
            header: Header {
                frame_id: "map".into(),
                ..Header::default()
            },
            cluster_id,
            position: Point { x, y, z: 0.0 },
            node_count,
            action,
        };
        self.reports.publish(report).unwrap();
    }

    /// The newest plan that satisfies `wanted`, waiting up to 20 s.
    fn plan_where(
        &self,
        subscription: &ros2_client::Subscription<Plan>,
        wanted: impl Fn(&Plan) -> bool,
    ) -> Plan {
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut newest = None;
        while Instant::now() < deadline {
            while let Ok(Some((plan, _))) = subscription.take() {
                newest = Some(plan);
            }
            if let Some(plan) = newest.as_ref().filter(|p| wanted(p)) {
                return plan.clone();
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        panic!("no matching plan within 20 s; newest: {newest:?}");
    }
}

/// Each cluster once, every point in its disk, figures equal to a re-evaluation.
fn assert_valid(plan: &Plan, heads: &[(u32, f64, f64, u32)]) {
    let instance = Instance {
        start: PlanarPoint { x: 0.0, y: 0.0 },
        clusters: heads
            .iter()
            .map(
                |&(id, x, y, node_count)| uav_aoi_planner::instance::Cluster {
                    id,
                    x,
                    y,
                    node_count,
                },
            )
            .collect(),
    };
    let problem = Problem::new(&instance, &node_params()).unwrap();
    let mut ids: Vec<u32> = plan.waypoints.iter().map(|w| w.cluster_id).collect();
    ids.sort_unstable();
    let mut expected: Vec<u32> = heads.iter().map(|h| h.0).collect();
    expected.sort_unstable();
    assert_eq!(ids, expected);
    let visits: Vec<Visit> = plan
        .waypoints
        .iter()
        .map(|w| {
            let cluster = heads.iter().position(|h| h.0 == w.cluster_id).unwrap();
            let point = Point2::new(w.position.x, w.position.y);
            assert!(problem.is_in_disk(cluster, point));
            assert_eq!(w.position.z, 100.0);
            Visit::at_point(&problem, cluster, point)
        })
        .collect();
    let metrics = evaluate(&problem, visits);
    assert!((metrics.total_aoi_s - plan.total_aoi).abs() <= 1e-9 * plan.total_aoi);
    assert!((metrics.oldest_aoi_s - plan.oldest_aoi).abs() <= 1e-9 * plan.oldest_aoi);
}

#[test]
fn reports_in_plans_out() {
    if !support::in_loopback_namespace("reports_in_plans_out") {
        return;
    }
    let shutdown = Arc::new(AtomicBool::new(false));
    let log_dir = tempfile::tempdir().unwrap();
    let setup = NodeSetup {
        namespace: "/uav".into(),
        node_name: "uav_aoi_planner".into(),
        params: Params {
            log_enabled: true,
            log_dir: log_dir.path().to_string_lossy().into_owned(),
            ..node_params()
        },
    };
    let node_shutdown = Arc::clone(&shutdown);
    let node_thread = std::thread::spawn(move || node::run(setup, node_shutdown));

    let context = Context::new().unwrap();
    let mut peer = Peer::new(&context, "/uav");
    let executor_node_spinner = peer.node.spinner().unwrap();
    std::thread::spawn(move || smol::block_on(executor_node_spinner.spin()));

    let heads = [
        (3, 1000.0, 0.0, 10),
        (8, 1000.0, 1000.0, 20),
        (5, 0.0, 1000.0, 30),
        (9, 2500.0, 400.0, 5),
    ];
    // Reports sent before discovery completes may be lost; resend until the plan covers them.
    let deadline = Instant::now() + Duration::from_secs(20);
    let first = loop {
        for &(id, x, y, n) in &heads {
            peer.send(id, x, y, n, ClusterReport::ACTION_UPSERT);
        }
        std::thread::sleep(Duration::from_millis(300));
        let mut newest = None;
        while let Ok(Some((plan, _))) = peer.plans.take() {
            newest = Some(plan);
        }
        if let Some(plan) = newest.filter(|p| p.waypoints.len() == heads.len()) {
            break plan;
        }
        assert!(Instant::now() < deadline, "no plan for the first reports");
    };
    assert_eq!(first.status, Plan::STATUS_OK);
    assert_eq!(first.strategy, "exact");
    assert_valid(&first, &heads);

    // A bad report is dropped, the node keeps serving.
    peer.send(7, f64::NAN, 0.0, 5, ClusterReport::ACTION_UPSERT);
    peer.send(9, 0.0, 0.0, 0, ClusterReport::ACTION_REMOVE);
    let after_remove = peer.plan_where(&peer.plans, |p| p.waypoints.len() == 3);
    assert!(after_remove.plan_seq > first.plan_seq);
    assert_valid(&after_remove, &heads[..3]);

    // A late joiner gets the latest plan.
    let late = Peer::subscribe_plans(&mut peer.node, "/uav");
    let latched = peer.plan_where(&late, |_| true);
    assert_eq!(latched.plan_seq, after_remove.plan_seq);

    for &(id, ..) in &heads[..3] {
        peer.send(id, 0.0, 0.0, 0, ClusterReport::ACTION_REMOVE);
    }
    let empty = peer.plan_where(&peer.plans, |p| p.status == Plan::STATUS_NO_CLUSTERS);
    assert!(empty.waypoints.is_empty());

    shutdown.store(true, Ordering::SeqCst);
    node_thread.join().unwrap().unwrap();

    // The recording replays exactly; a tampered one does not; a truncated one is refused.
    let recording = recorded_file(log_dir.path());
    let report = replay::replay(&recording).unwrap();
    assert!(report.plans_checked >= 3, "{report:?}");
    assert!(report.differences.is_empty(), "{:?}", report.differences);
    let tampered = log_dir.path().join("tampered.mcap");
    tampered_copy(&recording, &tampered);
    let report = replay::replay(&tampered).unwrap();
    assert!(!report.differences.is_empty());
    let bytes = std::fs::read(&recording).unwrap();
    let truncated = log_dir.path().join("truncated.mcap");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let err = replay::replay(&truncated).unwrap_err();
    assert!(err.to_string().contains("truncated or corrupt"), "{err}");
}
