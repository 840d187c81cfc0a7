//! Setting the node up on DDS: the participant, the node with every parameter declared and
//! validated by `Params`, its subscription, publishers and services.

use std::collections::BTreeMap;
use std::net::{IpAddr, Ipv4Addr};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use ros2_client::{Context, Node, NodeName, NodeOptions, ParameterValue};
use rustdds::dds::CreateError;
use rustdds::{DomainParticipantBuilder, DomainParticipantSecurityConfigFiles};

use super::environment::{self, Discovery, DiscoveryRange};
use super::lifecycle::LifecycleServer;
use super::services::{Service, ServiceSite};
use super::undecodable::Undecodable;
use super::{NodeError, NodeSetup};
use crate::interfaces::messages::{
    BatteryState, ClusterReport, DiagnosticArray, DistroMarkerArray, FleetPlan as FleetPlanMessage,
    Path as PathMessage, Plan as PlanMessage, TriggerRequest, TriggerResponse, UavState,
};
use crate::params::Params;
use crate::plan::check_model_folders;
use crate::ros::error::dds_error;
use crate::ros::security::{Security, SecurityError};
use crate::ros::topics::{self, DdsTopic, READ_RETRY};

/// The node's parameters as the parameter services change them, whether they changed since
/// the loop last looked, and which were set at run time (for the durable world state).
#[derive(Clone)]
pub struct SharedParams {
    pub current: Arc<Mutex<Params>>,
    pub changed: Arc<AtomicBool>,
    pub set_at_run_time: Arc<Mutex<BTreeMap<String, serde_json::Value>>>,
    /// Whether the node holds clusters or UAV states (set by the loop): they were placed
    /// through the datum, so it may not change until `~/clear`.
    pub mission_held: Arc<AtomicBool>,
}

impl SharedParams {
    fn new(params: &Params, set_at_run_time: BTreeMap<String, serde_json::Value>) -> Self {
        Self {
            current: Arc::new(Mutex::new(params.clone())),
            changed: Arc::new(AtomicBool::new(false)),
            set_at_run_time: Arc::new(Mutex::new(set_at_run_time)),
            mission_held: Arc::new(AtomicBool::new(false)),
        }
    }

    /// The current parameters, and whether a set request changed them since the last call.
    pub fn take(&self) -> (Params, bool) {
        let changed = self.changed.swap(false, Ordering::SeqCst);
        (self.current.lock().expect("params lock").clone(), changed)
    }
}

/// Everything the node has on DDS.
pub struct Dds {
    pub node: Node,
    /// The node's participant: what it has discovered (the PX4 bridge checks PX4's topics).
    pub participant: rustdds::DomainParticipant,
    pub params: SharedParams,
    pub reports: Inbox<ClusterReport>,
    /// One UAV in the node's namespace, or each UAV of `fleet` in its own.
    pub uavs: Vec<UavTopics>,
    pub diagnostics: ros2_client::Publisher<DiagnosticArray>,
    /// Fleet mode: the assignment of every fleet plan.
    pub fleet_plan: Option<ros2_client::Publisher<FleetPlanMessage>>,
    pub replan: TriggerServer,
    pub clear: TriggerServer,
    pub lifecycle: LifecycleServer,
    pub private_namespace: String,
}

/// What one UAV sends and is sent.
pub struct UavTopics {
    /// Its fleet name; empty for the node's own UAV.
    pub name: String,
    pub states: Inbox<UavState>,
    pub batteries: Inbox<BatteryState>,
    pub plan: ros2_client::Publisher<PlanMessage>,
    pub path: ros2_client::Publisher<PathMessage>,
    pub markers: ros2_client::Publisher<DistroMarkerArray>,
    /// Its PX4's topics, with `px4_bridge` on.
    #[cfg(feature = "px4")]
    pub px4: Option<Px4Topics>,
}

/// One PX4's `/fmu/out` telemetry and `/fmu/in` commands.
#[cfg(feature = "px4")]
pub struct Px4Topics {
    /// Its namespace (`px4_namespace`, or the fleet UAV's).
    pub namespace: String,
    pub position: Inbox<crate::px4::messages::VehicleLocalPosition>,
    pub status: Inbox<crate::px4::messages::VehicleStatus>,
    pub battery: Inbox<crate::px4::messages::BatteryStatus>,
    pub land_detected: Inbox<crate::px4::messages::VehicleLandDetected>,
    pub ack: Inbox<crate::px4::messages::VehicleCommandAck>,
    pub mode: ros2_client::Publisher<crate::px4::messages::OffboardControlMode>,
    pub setpoint: ros2_client::Publisher<crate::px4::messages::TrajectorySetpoint>,
    pub command: ros2_client::Publisher<crate::px4::messages::VehicleCommand>,
}

#[cfg(feature = "px4")]
impl Px4Topics {
    fn open(node: &mut Node, namespace: &str) -> Result<Self, NodeError> {
        use crate::px4::topics as px4;
        let out = px4::out_namespace(namespace);
        let into = px4::in_namespace(namespace);
        Ok(Self {
            namespace: namespace.to_owned(),
            position: Inbox::open(node, px4::VEHICLE_LOCAL_POSITION, &out, &out)?,
            status: Inbox::open(node, px4::VEHICLE_STATUS, &out, &out)?,
            battery: Inbox::open(node, px4::BATTERY_STATUS, &out, &out)?,
            land_detected: Inbox::open(node, px4::VEHICLE_LAND_DETECTED, &out, &out)?,
            ack: Inbox::open(node, px4::VEHICLE_COMMAND_ACK, &out, &out)?,
            mode: publisher(node, px4::OFFBOARD_CONTROL_MODE, &into)?,
            setpoint: publisher(node, px4::TRAJECTORY_SETPOINT, &into)?,
            command: publisher(node, px4::VEHICLE_COMMAND, &into)?,
        })
    }
}

/// A subscription, and the topic and type it is named by when a sample fails to decode.
pub struct Inbox<M: 'static> {
    pub subscription: ros2_client::Subscription<M>,
    /// As `ros2 topic list` shows it, e.g. `/uav/uav_state`.
    pub topic: String,
    /// The ROS type it decodes, e.g. `uav_aoi_planner/msg/UavState`.
    pub type_name: String,
}

impl<M> Inbox<M> {
    /// A sample of this inbox that failed to decode, for `reason`.
    pub(super) fn undecodable(&self, reason: String) -> Undecodable {
        Undecodable {
            topic: self.topic.clone(),
            type_name: self.type_name.clone(),
            reason,
        }
    }
}

impl<M: serde::de::DeserializeOwned + 'static> Inbox<M> {
    /// A subscription to `def` in `namespace` (`""`: the node's own, `node_namespace`).
    fn open(
        node: &mut Node,
        def: topics::TopicDef,
        namespace: &str,
        node_namespace: &str,
    ) -> Result<Self, NodeError> {
        let topic = def.create(node, namespace)?;
        let shown_in = match namespace {
            "" => node_namespace,
            own => own,
        };
        Ok(Self {
            subscription: node
                .create_subscription::<M>(&topic, None)
                .map_err(dds_error)?,
            topic: def.full_name(shown_in),
            type_name: def.ros_type(),
        })
    }

    /// The next sample waiting, if any; `Err` with the reason for one that failed to decode
    /// (the reader has moved past it: the next call gives the next sample).
    pub fn take(&self) -> Result<Option<M>, String> {
        match self.subscription.take() {
            Ok(sample) => Ok(sample.map(|(message, _)| message)),
            Err(ros2_client::ReadError::Deserialization { reason }) => Err(reason),
            // Nothing else can be read now (a reader whose DDS threads are gone).
            Err(_) => Ok(None),
        }
    }

    /// The next sample that arrives; `Err` as in `take`.
    pub async fn next(&self) -> Result<M, String> {
        loop {
            match self.subscription.async_take().await {
                Ok((message, _)) => return Ok(message),
                Err(ros2_client::ReadError::Deserialization { reason }) => return Err(reason),
                // A reader that cannot read now (its DDS threads gone): wait, do not spin.
                Err(_) => {
                    smol::Timer::after(READ_RETRY).await;
                }
            }
        }
    }
}

impl UavTopics {
    /// The topics of the UAV `name` in `namespace` (`""`: the node's own, `node_namespace`),
    /// and of its PX4 in `px4_namespace` (with the bridge on).
    fn open(
        node: &mut Node,
        name: &str,
        namespace: &str,
        node_namespace: &str,
        px4_namespace: Option<&str>,
    ) -> Result<Self, NodeError> {
        #[cfg(not(feature = "px4"))]
        let _no_bridge_in_this_build = px4_namespace;
        Ok(Self {
            #[cfg(feature = "px4")]
            px4: px4_namespace
                .map(|px4_namespace| Px4Topics::open(node, px4_namespace))
                .transpose()?,
            name: name.to_owned(),
            states: Inbox::open(node, topics::UAV_STATE, namespace, node_namespace)?,
            batteries: Inbox::open(node, topics::BATTERY_STATE, namespace, node_namespace)?,
            plan: publisher(node, topics::PLAN, namespace)?,
            path: publisher(node, topics::PLAN_PATH, namespace)?,
            markers: publisher(node, topics::PLAN_MARKERS, namespace)?,
        })
    }
}

impl Dds {
    /// The node `setup` names on a new participant, with its topics and services;
    /// `set_at_run_time` are the parameters a restored world state set.
    pub fn open(
        setup: &NodeSetup,
        set_at_run_time: BTreeMap<String, serde_json::Value>,
    ) -> Result<Self, NodeError> {
        let domain_participant = participant(&setup.security)?;
        let context =
            Context::from_domain_participant(domain_participant.clone()).map_err(dds_error)?;
        let params = SharedParams::new(&setup.params, set_at_run_time);
        let services =
            environment::service_mapping(std::env::var("RMW_IMPLEMENTATION").ok().as_deref())?;
        let node_name = NodeName::new(&setup.namespace, &setup.node_name).map_err(|e| {
            NodeError::Name(format!("{}/{}: {e:?}", setup.namespace, setup.node_name))
        })?;
        let mut node = context
            .new_node(
                node_name,
                parameter_options(&setup.params, &params).parameter_service_mapping(services),
            )
            .map_err(dds_error)?;
        // Topic names are relative: they live in the node's namespace (a fleet UAV's in its
        // own, `/<uav>/...`); /diagnostics is global.
        let own = setup.namespace.as_str();
        let reports = Inbox::open(&mut node, topics::CLUSTER_REPORTS, "", own)?;
        let fleet = &setup.params.node.fleet;
        let px4_namespaces = px4_namespaces(&setup.params);
        let px4 = |k: usize| px4_namespaces.as_ref().map(|names| names[k].as_str());
        let uavs = match fleet.is_empty() {
            true => vec![UavTopics::open(&mut node, "", "", own, px4(0))?],
            false => (fleet.iter().enumerate())
                .map(|(k, name)| UavTopics::open(&mut node, name, &format!("/{name}"), own, px4(k)))
                .collect::<Result<_, _>>()?,
        };
        let fleet_plan = match fleet.is_empty() {
            true => None,
            false => Some(publisher(&mut node, topics::FLEET_PLAN, "")?),
        };
        let private_namespace = setup.qualified_name();
        let site = ServiceSite {
            mapping: services,
            namespace: &private_namespace,
        };
        Ok(Self {
            replan: site.serve(&mut node, "replan", TRIGGER)?,
            clear: site.serve(&mut node, "clear", TRIGGER)?,
            lifecycle: LifecycleServer::open(&mut node, services, &private_namespace)?,
            diagnostics: publisher(&mut node, topics::DIAGNOSTICS, "/")?,
            node,
            participant: domain_participant,
            params,
            reports,
            uavs,
            fleet_plan,
            private_namespace,
        })
    }
}

fn publisher<M: serde::Serialize>(
    node: &mut Node,
    topic: topics::TopicDef,
    namespace: &str,
) -> Result<ros2_client::Publisher<M>, NodeError> {
    let topic = topic.create(node, namespace)?;
    node.create_publisher(&topic, None).map_err(dds_error)
}

/// Each UAV's PX4 namespace, with the bridge on (a build without it has none).
fn px4_namespaces(params: &Params) -> Option<Vec<String>> {
    #[cfg(feature = "px4")]
    if params.node.px4_bridge != crate::params::Px4Bridge::Off {
        return Some(crate::px4::topics::vehicle_namespaces(
            &params.node.px4_namespace,
            &params.node.fleet,
        ));
    }
    let _no_bridge = params;
    None
}

/// Every parameter declared with its value; a set request is validated by `Params` (and the
/// model folders it names checked), then applied and flagged for the loop.
fn parameter_options(initial: &Params, shared: &SharedParams) -> NodeOptions {
    let mut options = NodeOptions::new().enable_rosout(true);
    for (name, value) in initial.to_json_map() {
        options = options.declare_parameter(&name, parameter_value(&name, &value));
    }
    let validated = Arc::clone(&shared.current);
    let mission_held = Arc::clone(&shared.mission_held);
    options = options.parameter_validator(Box::new(move |name, value| {
        let value =
            json_value(value).ok_or_else(|| format!("{name}: unsupported parameter type"))?;
        let current = validated.lock().expect("params lock").clone();
        let changed = current.with_value(name, value).map_err(|e| e.to_string())?;
        if changed.node.fleet != current.node.fleet {
            return Err(
                "fleet is fixed when the node starts: restart the node to change it".into(),
            );
        }
        if changed.datum().ok() != current.datum().ok() && mission_held.load(Ordering::SeqCst) {
            return Err(format!(
                "{name}: the datum placed the clusters and UAV states the node holds; a new \
                 one would move them: call ~/clear first"
            ));
        }
        check_model_folders(&changed).map_err(|e| e.to_string())
    }));
    let applied = Arc::clone(&shared.current);
    let changed = Arc::clone(&shared.changed);
    let set_at_run_time = Arc::clone(&shared.set_at_run_time);
    options.parameter_set_action(Box::new(move |name, value| {
        let value =
            json_value(value).ok_or_else(|| format!("{name}: unsupported parameter type"))?;
        let mut current = applied.lock().expect("params lock");
        *current = current
            .with_value(name, value.clone())
            .map_err(|e| e.to_string())?;
        set_at_run_time
            .lock()
            .expect("params lock")
            .insert(name.to_owned(), value);
        changed.store(true, Ordering::SeqCst);
        Ok(())
    }))
}

/// A DDS participant on `ROS_DOMAIN_ID`, discovering others as `Discovery::from_env` says,
/// secured as `security` says.
pub(crate) fn participant(security: &Security) -> Result<rustdds::DomainParticipant, NodeError> {
    let domain = match std::env::var("ROS_DOMAIN_ID") {
        Ok(text) if !text.trim().is_empty() => text
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or(NodeError::DomainId(text))?,
        _ => 0,
    };
    let var = |name| std::env::var(name).ok();
    let discovery = Discovery::from_env(
        var("ROS_AUTOMATIC_DISCOVERY_RANGE").as_deref(),
        var("ROS_LOCALHOST_ONLY").as_deref(),
        var("ROS_STATIC_PEERS").as_deref(),
    )?;
    let mut builder =
        DomainParticipantBuilder::new(domain).with_static_peers(discovery.static_peers);
    match discovery.range {
        DiscoveryRange::Off => {
            builder = builder
                .with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)])
                .same_host_loopback(false);
        }
        DiscoveryRange::Localhost => {
            builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
        }
        DiscoveryRange::Subnet => {}
    }
    let Security::Enclave { enclave, dir } = security else {
        return builder.build().map_err(dds_error);
    };
    // SROS2 keys are not encrypted: no password.
    let files = DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new());
    builder
        .builtin_security(files)
        .build()
        .map_err(|error| match error {
            CreateError::NotAllowedBySecurity { reason } => {
                NodeError::Security(SecurityError::Refused {
                    enclave: enclave.clone(),
                    dir: dir.clone(),
                    reason,
                })
            }
            other => dds_error(other),
        })
}

/// `value` of the parameter `name` as ROS 2 types it.
fn parameter_value(name: &str, value: &serde_json::Value) -> ParameterValue {
    match value {
        serde_json::Value::Bool(b) => ParameterValue::Boolean(*b),
        serde_json::Value::Number(n) if n.is_f64() => {
            ParameterValue::Double(n.as_f64().unwrap_or_default())
        }
        serde_json::Value::Number(n) => ParameterValue::Integer(n.as_i64().unwrap_or(i64::MAX)),
        serde_json::Value::String(s) => ParameterValue::String(s.clone()),
        // The list parameters: `fleet_bases_m`, coordinates; `fleet`, names.
        serde_json::Value::Array(items) if name == "fleet_bases_m" => ParameterValue::DoubleArray(
            items
                .iter()
                .map(|item| item.as_f64().unwrap_or(f64::NAN))
                .collect(),
        ),
        serde_json::Value::Array(items) => ParameterValue::StringArray(
            items
                .iter()
                .map(|item| {
                    item.as_str()
                        .map_or_else(|| item.to_string(), str::to_owned)
                })
                .collect(),
        ),
        // An optional number left unset (the datum's): NaN, as ROS 2 users give it.
        serde_json::Value::Null => ParameterValue::Double(f64::NAN),
        other => ParameterValue::String(other.to_string()),
    }
}

fn json_value(value: &ParameterValue) -> Option<serde_json::Value> {
    Some(match value {
        ParameterValue::Boolean(b) => serde_json::json!(b),
        ParameterValue::Integer(i) => serde_json::json!(i),
        ParameterValue::Double(d) => serde_json::json!(d),
        ParameterValue::String(s) => serde_json::json!(s),
        ParameterValue::StringArray(items) => serde_json::json!(items),
        ParameterValue::DoubleArray(items) => serde_json::json!(items),
        _ => return None,
    })
}

pub type TriggerServer = Service<TriggerRequest, TriggerResponse>;

/// `std_srvs/srv/Trigger`, the type of `~/replan` and `~/clear`.
const TRIGGER: (&str, &str) = ("std_srvs", "Trigger");

/// What a `ros_distro` that this build's discovery layout does not match leaves out. Only the
/// discovery layout is fixed at build time (ros2-client's features); the marker layout follows
/// the parameter.
pub(crate) fn distro_mismatch(wanted: crate::params::RosDistro) -> Option<String> {
    use ros2_client::RosDistro as Built;
    let built = ros2_client::COMPILED_ROS_DISTRO;
    let humble_layout = built <= Built::Humble;
    let wants_humble = wanted == crate::params::RosDistro::Humble;
    (humble_layout != wants_humble).then(|| {
        format!(
            "ros_distro is {wanted:?} but this build announces ros_discovery_info in {built}'s \
             layout: plan_markers follow ros_distro, while `ros2 node list` on {wanted:?} will \
             not list this node (build with --features {} to match)",
            if wants_humble {
                "learned,plots,humble --no-default-features"
            } else {
                "jazzy"
            }
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(feature = "jazzy")]
    #[test]
    fn a_humble_ros_distro_on_a_jazzy_build_is_warned_about() {
        use crate::params::RosDistro;
        assert_eq!(distro_mismatch(RosDistro::Jazzy), None);
        let warning = distro_mismatch(RosDistro::Humble).unwrap();
        assert!(warning.contains("ros2 node list"), "{warning}");
    }
}
