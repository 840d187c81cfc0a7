//! The test's side of the conversation: a ros2-client participant that reports clusters, reads
//! plans and diagnostics and calls the node's services.

use std::time::{Duration, Instant};

use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
use ros2_client::{
    Client, Context, Message, Name, Node, NodeName, NodeOptions, Parameter, ParameterValue,
    Publisher, QosProfile, ServiceMapping, ServiceTypeName, Subscription,
};
use uav_aoi_planner::interfaces::messages::{ClusterReport, DiagnosticArray, Header, Plan, Point};
use uav_aoi_planner::ros::topics::{self, DdsTopic};

/// A node `/test/<name>` on a context of its own, publishing cluster reports to the node in
/// `namespace` and subscribed to its plans.
pub struct Peer {
    pub node: Node,
    pub reports: Publisher<ClusterReport>,
    pub plans: Subscription<Plan>,
    context: Context,
    namespace: String,
}

impl Peer {
    pub fn new(name: &str, namespace: &str) -> Self {
        let context = Context::new().expect("a DDS participant");
        let mut node = context
            .new_node(NodeName::new("/test", name).unwrap(), NodeOptions::new())
            .unwrap();
        let reports_topic = topics::CLUSTER_REPORTS.create(&node, namespace).unwrap();
        let reports = node.create_publisher(&reports_topic, None).unwrap();
        let plans_topic = topics::PLAN.create(&node, namespace).unwrap();
        let plans = node.create_subscription(&plans_topic, None).unwrap();
        Self {
            node,
            reports,
            plans,
            context,
            namespace: namespace.to_owned(),
        }
    }

    /// Runs the peer node's spinner on a thread of its own (service clients need it).
    pub fn spin(&mut self) {
        let spinner = self.node.spinner().unwrap();
        std::thread::spawn(move || smol::block_on(spinner.spin()));
    }

    /// A second subscription of the plans: a late joiner.
    pub fn subscribe_plans(&mut self) -> Subscription<Plan> {
        let topic = topics::PLAN.create(&self.node, &self.namespace).unwrap();
        self.node.create_subscription(&topic, None).unwrap()
    }

    /// A subscription of `/diagnostics`.
    pub fn subscribe_diagnostics(&mut self) -> Subscription<DiagnosticArray> {
        let topic = topics::DIAGNOSTICS.create(&self.node, "/").unwrap();
        self.node.create_subscription(&topic, None).unwrap()
    }

    /// A subscription of `/rosout`, where the node logs.
    pub fn subscribe_rosout(&mut self) -> Subscription<ros2_client::log::Log> {
        let topic = self.context.get_rosout_topic();
        self.node.create_subscription(&topic, None).unwrap()
    }

    /// A client of the service `base` of the node `<namespace>/uav_aoi_planner`, of type
    /// `package/srv/type_name`, in the request/reply mapping of Fast DDS.
    pub fn service_client<Req, Resp>(
        &mut self,
        base: &str,
        package: &str,
        type_name: &str,
    ) -> Client<Req, Resp>
    where
        Req: Message + Clone + 'static,
        Resp: Message + 'static,
    {
        let node_path = format!("{}/uav_aoi_planner", self.namespace);
        let qos = QosProfile::publisher_default();
        self.node
            .create_client(
                ServiceMapping::Enhanced,
                &Name::new(&node_path, base).unwrap(),
                &ServiceTypeName::new(package, type_name),
                qos.clone(),
                qos,
            )
            .unwrap()
    }

    /// Publishes a report of cluster `cluster_id` at (`x`, `y`) with `node_count` nodes.
    pub fn send(&self, cluster_id: u32, x: f64, y: f64, node_count: u32, action: u8) {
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

    /// Sends `before` (id, x, y, node count, action), then `heads` as upserts, again and again
    /// (reports sent before discovery completes may be lost) until a plan covers the heads.
    pub fn first_plan_for(
        &self,
        heads: &[(u32, f64, f64, u32)],
        before: &[(u32, f64, f64, u32, u8)],
    ) -> Plan {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            for &(id, x, y, n, action) in before {
                self.send(id, x, y, n, action);
            }
            for &(id, x, y, n) in heads {
                self.send(id, x, y, n, ClusterReport::ACTION_UPSERT);
            }
            std::thread::sleep(Duration::from_millis(300));
            let newest = std::iter::from_fn(|| self.plans.take().ok().flatten()).last();
            if let Some((plan, _)) = newest.filter(|(p, _)| p.waypoints.len() == heads.len()) {
                return plan;
            }
            assert!(Instant::now() < deadline, "no plan for the first reports");
        }
    }

    /// The newest plan on the peer's subscription that satisfies `wanted`, waiting up to 20 s.
    pub fn plan_where(&self, wanted: impl Fn(&Plan) -> bool) -> Plan {
        newest_plan_where(&self.plans, wanted)
    }
}

/// The newest plan on `subscription` that satisfies `wanted`, waiting up to 20 s.
pub fn newest_plan_where(
    subscription: &Subscription<Plan>,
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

/// Calls a service, retrying until the server has been discovered.
pub fn call<Req, Resp>(client: &Client<Req, Resp>, request: Req) -> Resp
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    let deadline = Instant::now() + Duration::from_secs(20);
    while Instant::now() < deadline {
        let id = client.send_request(request.clone()).unwrap();
        let answered_by = Instant::now() + Duration::from_millis(500);
        while Instant::now() < answered_by {
            if let Ok(Some((reply_to, response))) = client.receive_response() {
                if reply_to == id {
                    return response;
                }
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    panic!("no response from the service");
}

/// Sets one parameter through `~/set_parameters`: whether it was taken, and why not.
pub fn set_parameter(
    client: &Client<SetParametersRequest, SetParametersResponse>,
    name: &str,
    value: ParameterValue,
) -> (bool, String) {
    let request = SetParametersRequest {
        parameter: vec![Parameter {
            name: name.into(),
            value,
        }
        .into()],
    };
    let result = call(client, request).results.remove(0);
    (result.successful, result.reason)
}
