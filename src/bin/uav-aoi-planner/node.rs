//! `node` (the ROS 2 node), `simulate-heads` (a stand-in for the ground network),
//! `simulate-flight` (a stand-in for a UAV flying the node's plans) and `simulate-fleet` (for a
//! fleet flying a fleet node's plans).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::Context;
use uav_aoi_planner::instance::InstanceDistribution;
use uav_aoi_planner::interfaces::messages::Plan as PlanMessage;
use uav_aoi_planner::ros::args::RosArgs;
use uav_aoi_planner::ros::node::{self, NodeSetup};
use uav_aoi_planner::ros::security::Security;
use uav_aoi_planner::ros::simulated_fleet::{self, FleetFlightConfig};
use uav_aoi_planner::ros::simulated_flight::{self, FlightConfig, SimulatedBattery};
use uav_aoi_planner::ros::simulated_heads;
use uav_aoi_planner::Instance;

use crate::common::{duration_arg, emit, load_params, write_output};

#[derive(clap::Args)]
pub struct NodeArgs {
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "ROS_ARGS"
    )]
    ros_args: Vec<String>,
}

/// SROS2 for a stand-in's participant (with `ROS_SECURITY_ENABLE=true`).
#[derive(clap::Args)]
struct EnclaveArg {
    /// The SROS2 enclave, e.g. /operator (ROS_SECURITY_ENCLAVE_OVERRIDE wins over it).
    #[arg(long)]
    enclave: Option<String>,
}

impl EnclaveArg {
    fn security(&self) -> anyhow::Result<Security> {
        let security = Security::from_process(self.enclave.as_deref())?;
        warn_if_unsecured(&security);
        Ok(security)
    }
}

/// Permissive security without credentials runs unsecured: say so, as rcl does.
fn warn_if_unsecured(security: &Security) {
    if let Some(warning) = security.warning() {
        eprintln!("warning: {warning}");
    }
}

#[derive(clap::Args)]
pub struct SimulateHeadsArgs {
    #[command(flatten)]
    enclave: EnclaveArg,
    /// Instance JSON file; without it, an instance is drawn with --clusters and --seed.
    #[arg(long)]
    instance: Option<PathBuf>,
    #[arg(long, default_value_t = 10)]
    clusters: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Namespace of the node.
    #[arg(long, default_value = "/uav")]
    namespace: String,
    #[arg(long, default_value = "map")]
    frame_id: String,
    /// Give up after this many seconds.
    #[arg(long, default_value_t = 30.0)]
    timeout_s: f64,
}

#[derive(clap::Args)]
pub struct SimulateFlightArgs {
    #[command(flatten)]
    enclave: EnclaveArg,
    /// Instance JSON file (its start is the base); without it, one is drawn with --clusters
    /// and --seed.
    #[arg(long)]
    instance: Option<PathBuf>,
    #[arg(long, default_value_t = 8)]
    clusters: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Heads that appear mid-flight (drawn like `gen --seed SEED+1`, with new ids).
    #[arg(long, default_value_t = 2)]
    new_heads: usize,
    /// They appear once this many clusters are collected (default: half of them).
    #[arg(long)]
    new_heads_after: Option<usize>,
    /// The node's parameter file, for the speed, tau and battery the UAV flies with (default:
    /// defaults). With `battery_capacity_j` > 0 the UAV spends energy, reports it on
    /// `battery_state` and fails if the battery runs dry.
    #[arg(long)]
    params_file: Option<PathBuf>,
    /// Joules the UAV spends per joule the model predicts (above 1: a headwind).
    #[arg(long, default_value_t = 1.0)]
    spend_factor: f64,
    /// Simulated seconds per second of wall clock.
    #[arg(long, default_value_t = 100.0)]
    time_scale: f64,
    #[arg(long, default_value = "/uav")]
    namespace: String,
    #[arg(long, default_value = "map")]
    frame_id: String,
    /// Give up waiting for any one plan after this many seconds.
    #[arg(long, default_value_t = 30.0)]
    timeout_s: f64,
    /// Write the flight's JSON here (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(clap::Args)]
pub struct SimulateFleetArgs {
    #[command(flatten)]
    enclave: EnclaveArg,
    /// Instance JSON file (its start is every UAV's base); without it, one is drawn with
    /// --clusters and --seed.
    #[arg(long)]
    instance: Option<PathBuf>,
    #[arg(long, default_value_t = 20)]
    clusters: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The UAVs, as the node's `fleet` parameter lists them.
    #[arg(long, value_delimiter = ',', default_value = "uav1,uav2,uav3")]
    uavs: Vec<String>,
    /// UAV:N: that UAV falls silent after its N-th collection (to see its clusters reassigned).
    #[arg(long)]
    silent_after: Option<String>,
    /// The node's parameter file, for the speed and tau the UAVs fly with (default: defaults).
    #[arg(long)]
    params_file: Option<PathBuf>,
    /// Simulated seconds per second of wall clock.
    #[arg(long, default_value_t = 100.0)]
    time_scale: f64,
    /// Namespace of the fleet node.
    #[arg(long, default_value = "/fleet")]
    namespace: String,
    #[arg(long, default_value = "map")]
    frame_id: String,
    /// Give up after this many seconds without progress.
    #[arg(long, default_value_t = 30.0)]
    timeout_s: f64,
    /// Write the flights' JSON here (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: NodeArgs) -> anyhow::Result<ExitCode> {
    let setup = NodeSetup::from_args(&RosArgs::parse(&args.ros_args)?)?;
    warn_if_unsecured(&setup.security);
    let shutdown = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&shutdown))
            .context("cannot install the signal handler")?;
    }
    node::run(setup, shutdown)?;
    Ok(ExitCode::SUCCESS)
}

pub fn simulate_heads(args: SimulateHeadsArgs) -> anyhow::Result<ExitCode> {
    let instance = match &args.instance {
        Some(path) => Instance::from_json_file(path)?,
        None => InstanceDistribution::default().generate(args.clusters, args.seed),
    };
    let timeout = duration_arg("--timeout-s", args.timeout_s)?;
    let security = args.enclave.security()?;
    let plan = simulated_heads::report_and_wait(
        &instance,
        &args.namespace,
        &args.frame_id,
        timeout,
        &security,
    )?
    .with_context(|| {
        format!(
            "no plan from a node in {} within {} s",
            args.namespace, args.timeout_s
        )
    })?;
    emit(&plan_text(&plan))?;
    Ok(ExitCode::SUCCESS)
}

pub fn simulate_flight(args: SimulateFlightArgs) -> anyhow::Result<ExitCode> {
    let distribution = InstanceDistribution::default();
    let instance = match &args.instance {
        Some(path) => Instance::from_json_file(path)?,
        None => distribution.generate(args.clusters, args.seed),
    };
    anyhow::ensure!(
        args.time_scale.is_finite() && args.time_scale > 0.0,
        "--time-scale: {} must be finite and > 0",
        args.time_scale
    );
    let params = load_params(args.params_file.as_deref())?;
    params.validate()?;
    anyhow::ensure!(
        args.spend_factor.is_finite() && args.spend_factor > 0.0,
        "--spend-factor: {} must be finite and > 0",
        args.spend_factor
    );
    let first_new_id = instance
        .clusters
        .iter()
        .map(|c| c.id + 1)
        .max()
        .unwrap_or(0);
    let new_heads = distribution
        .generate(args.new_heads, args.seed.wrapping_add(1))
        .clusters
        .into_iter()
        .zip(first_new_id..)
        .map(|(cluster, id)| uav_aoi_planner::instance::Cluster { id, ..cluster })
        .collect();
    let config = FlightConfig {
        namespace: args.namespace,
        frame_id: args.frame_id,
        speed_mps: params.model.speed_mps,
        node_collection_time_s: params.model.node_collection_time_s,
        time_scale: args.time_scale,
        new_heads,
        new_heads_after: args
            .new_heads_after
            .unwrap_or(instance.clusters.len().div_ceil(2).max(1)),
        plan_timeout: duration_arg("--timeout-s", args.timeout_s)?,
        battery: SimulatedBattery::from_params(&params, args.spend_factor),
        security: args.enclave.security()?,
    };
    let report = simulated_flight::fly(&instance, &config)?;
    eprint!("{}", flight_text(&report));
    let json = serde_json::to_string_pretty(&report).context("the flight report")?;
    write_output(args.out.as_deref(), &json)?;
    Ok(ExitCode::SUCCESS)
}

pub fn simulate_fleet(args: SimulateFleetArgs) -> anyhow::Result<ExitCode> {
    let instance = match &args.instance {
        Some(path) => Instance::from_json_file(path)?,
        None => InstanceDistribution::default().generate(args.clusters, args.seed),
    };
    anyhow::ensure!(
        args.time_scale.is_finite() && args.time_scale > 0.0,
        "--time-scale: {} must be finite and > 0",
        args.time_scale
    );
    anyhow::ensure!(!args.uavs.is_empty(), "--uavs: name at least one UAV");
    let silent_after = match &args.silent_after {
        None => None,
        Some(text) => {
            let parsed = text.split_once(':').and_then(|(uav, n)| {
                let k = args.uavs.iter().position(|name| name == uav)?;
                Some((k, n.parse::<usize>().ok()?))
            });
            Some(parsed.with_context(|| {
                format!("--silent-after {text:?}: expected UAV:N with UAV one of --uavs")
            })?)
        }
    };
    let params = load_params(args.params_file.as_deref())?;
    params.validate()?;
    let config = FleetFlightConfig {
        namespace: args.namespace,
        uavs: args.uavs,
        frame_id: args.frame_id,
        speed_mps: params.model.speed_mps,
        node_collection_time_s: params.model.node_collection_time_s,
        time_scale: args.time_scale,
        silent_after,
        timeout: duration_arg("--timeout-s", args.timeout_s)?,
        security: args.enclave.security()?,
    };
    let report = simulated_fleet::fly_fleet(&instance, &config)?;
    for flight in &report.uavs {
        let ids: Vec<u32> = flight.visits.iter().map(|v| v.cluster_id).collect();
        eprintln!(
            "{}: clusters {ids:?}, total AoI {:.1} s, mission {:.1} s{}",
            flight.uav,
            flight.total_aoi_s,
            flight.mission_time_s,
            if flight.silent { " (fell silent)" } else { "" }
        );
    }
    eprintln!("fleet total AoI {:.1} s", report.total_aoi_s);
    let json = serde_json::to_string_pretty(&report).context("the flights")?;
    write_output(args.out.as_deref(), &json)?;
    Ok(ExitCode::SUCCESS)
}

/// A flight as lines for a person.
fn flight_text(report: &simulated_flight::FlightReport) -> String {
    let mut text = format!(
        "flew {} clusters following plans {:?}\n",
        report.visits.len(),
        report.plans_followed
    );
    for v in &report.visits {
        text.push_str(&format!(
            "  {:7.1} s: cluster {:>4} at ({:8.1}, {:8.1}) m, {:5.1} s hover (plan {})\n",
            v.arrival_s, v.cluster_id, v.x, v.y, v.hover_s, v.plan_seq
        ));
    }
    text.push_str(&format!(
        "landed after {:.1} s: total AoI {:.1} s (the last plan predicted {:.1} s)\n",
        report.mission_time_s, report.total_aoi_s, report.last_plan_total_aoi_s
    ));
    if let Some(left_j) = report.energy_left_j {
        text.push_str(&format!(
            "battery on landing: {:.1} kJ left; clusters skipped for energy: {:?}\n",
            left_j / 1e3,
            report.skipped_cluster_ids
        ));
    }
    text
}

/// A plan message as lines for a person.
fn plan_text(plan: &PlanMessage) -> String {
    let mut text = format!(
        "plan {} ({}): {} waypoints, total AoI {:.1} s, oldest packet {:.1} s, mission {:.1} s, \
         energy {:.1} kJ, planned in {:.1} ms\n",
        plan.plan_seq,
        plan.strategy,
        plan.waypoints.len(),
        plan.total_aoi,
        plan.oldest_aoi,
        plan.mission_time,
        plan.energy / 1e3,
        plan.planning_time.as_secs_f64() * 1e3
    );
    for w in &plan.waypoints {
        text.push_str(&format!(
            "  cluster {:>4}: hover at ({:8.1}, {:8.1}) m for {:5.1} s, arrive at {:7.1} s\n",
            w.cluster_id,
            w.position.x,
            w.position.y,
            w.hover_duration.as_secs_f64(),
            w.time_from_start.as_secs_f64()
        ));
    }
    text
}

#[cfg(feature = "px4")]
#[derive(clap::Args)]
pub struct SimulatePx4Args {
    #[command(flatten)]
    enclave: EnclaveArg,
    /// PX4's namespace (`PX4_UXRCE_DDS_NS`); empty: `/fmu/...`.
    #[arg(long, default_value = "")]
    namespace: String,
    /// The EKF origin: LAT,LON,ALT (degrees, degrees, m above mean sea level).
    #[arg(long, default_value = "47.397742,8.545594,488")]
    origin: String,
    /// Horizontal speed limit (m/s): the node's speed_mps.
    #[arg(long, default_value_t = 15.0)]
    speed_mps: f64,
    /// Arm requests refused before one is accepted.
    #[arg(long, default_value_t = 0)]
    arm_refusals: u32,
    /// Publish on the topic names of a PX4 before v1.16 (`vehicle_status`, no `_v4`).
    #[arg(long)]
    unversioned: bool,
    /// Give up after this many seconds.
    #[arg(long, default_value_t = 120.0)]
    timeout_s: f64,
    /// Write the JSON report here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[cfg(feature = "px4")]
pub fn simulate_px4(args: SimulatePx4Args) -> anyhow::Result<ExitCode> {
    use uav_aoi_planner::geo::{Datum, Geodesy};
    use uav_aoi_planner::px4::frames::Px4Origin;
    use uav_aoi_planner::px4::simulated_vehicle::SimulatedConfig;
    let origin = Datum::parse(&args.origin, Geodesy::Px4Aeqd).context("--origin")?;
    anyhow::ensure!(
        args.speed_mps.is_finite() && args.speed_mps > 0.0,
        "--speed-mps: {} must be finite and > 0",
        args.speed_mps
    );
    let timeout = duration_arg("--timeout-s", args.timeout_s)?;
    let config = SimulatedConfig {
        arm_refusals: args.arm_refusals,
        ..SimulatedConfig::new(
            Px4Origin {
                latitude_deg: origin.latitude_deg,
                longitude_deg: origin.longitude_deg,
                altitude_m: origin.altitude_m,
            },
            args.speed_mps,
        )
    };
    let security = args.enclave.security()?;
    let report = uav_aoi_planner::ros::simulated_px4::fly(
        config,
        &args.namespace,
        args.unversioned,
        timeout,
        &security,
    )?;
    let text = serde_json::to_string(&report)?;
    write_output(args.out.as_deref(), &text)?;
    Ok(match report.landed_after_flight {
        true => ExitCode::SUCCESS,
        false => {
            eprintln!(
                "the simulated PX4 did not fly and land within {} s",
                args.timeout_s
            );
            ExitCode::FAILURE
        }
    })
}
