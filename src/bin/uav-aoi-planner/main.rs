//! The `uav-aoi-planner` command: generate instances, plan flights, train the networks, run the
//! ROS 2 node, replay recordings, compare strategies. One module per command; this file only
//! parses the command line and dispatches.

mod bench;
mod benchmark;
mod common;
mod export;
mod gen;
#[cfg(feature = "ros")]
mod node;
mod peer;
mod plan;
mod recordings;
#[cfg(feature = "learned")]
mod train;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Plans AoI-minimal data-collection flights for a UAV over a clustered IoT network.
///
/// Instances are JSON: {"start": {"x": 0.0, "y": 0.0}, "clusters": [{"id": 7, "x": 1200.5,
/// "y": 330.0, "node_count": 15}, ...]} with metres in one planar map frame; a mission in
/// progress adds "uav": {"x": .., "y": .., "packets_on_board": B, "age_on_board_s": A,
/// "oldest_age_on_board_s": A_max} (all but x, y optional, default 0) and is planned from there
/// to a landing at start. With "datum": {"latitude_deg", "longitude_deg", "altitude_m",
/// "geodesy"} (or --datum), the start and the clusters may give "latitude_deg" and
/// "longitude_deg" instead of x and y. Parameters (the
/// paper's Table I, the strategy and its knobs) come from a ROS 2 parameter file; see
/// config/uav_aoi_planner.yaml for every key with its default.
#[derive(Parser)]
#[command(version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write a random instance from the paper's distribution (heads uniform on [0, 3000]^2 m,
    /// node counts uniform on {5, 10, ..., 30}, base at the origin). The same seed gives the
    /// same file on every machine.
    Gen(gen::GenArgs),
    /// Plan a flight over every cluster of an instance and write the plan as JSON.
    ///
    /// Exit status: 0 with a plan (also for an empty instance, status "no_clusters", and for
    /// one an energy budget cut short, status "partial"); 3 when the SNR threshold cannot be met
    /// anywhere or the energy budget cannot even bring the UAV home (status "infeasible", the
    /// plan is still written); 1 on bad input; 2 on bad command-line usage.
    Plan(plan::PlanArgs),
    /// Write a plan as a mission file: QGroundControl .plan (take-off to H, the speed set to
    /// v_UAV, one waypoint per hover point holding for its hover time, return to launch;
    /// altitudes relative to home), QGC WPL 110 for Mission Planner and MAVProxy, GeoJSON or
    /// KML. Needs the plan's datum (`plan --datum`, or --datum here). A fleet plan gives one
    /// file per UAV. Files are replaced atomically.
    Export(export::ExportArgs),
    /// Train the transformer by REINFORCE with a greedy-rollout baseline. Writes into OUT:
    /// training.json, validation.csv (one row per epoch), checkpoint/ (every epoch) and model/
    /// (the best policy so far, loadable with `plan --model OUT/model`).
    #[cfg(feature = "learned")]
    Train(Box<train::TrainArgs>),
    /// Run the ROS 2 node: subscribes `cluster_reports`, publishes `plan`, serves `~/replan` and
    /// `~/clear`, in namespace /uav unless remapped. Takes ROS arguments:
    /// `node --ros-args -r __ns:=/uav3 -r __node:=NAME --params-file FILE -p NAME:=VALUE`.
    /// Honours ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY=1 and ROS_AUTOMATIC_DISCOVERY_RANGE. Stops
    /// cleanly on SIGINT and SIGTERM.
    #[cfg(feature = "ros")]
    Node(node::NodeArgs),
    /// Stand in for the ground network: publish the clusters of an instance (a file, or drawn
    /// like `gen`) as ClusterReports to a running node and print the final plan it answers with
    /// (anytime plans flagged `improving` are skipped).
    #[cfg(feature = "ros")]
    SimulateHeads(node::SimulateHeadsArgs),
    /// Stand in for a UAV: report the clusters of an instance to a running node, fly its plan
    /// in accelerated time, publish `uav_state` halfway along each leg and after each hover,
    /// add new heads mid-flight, follow every final replan (anytime plans flagged `improving`
    /// are skipped), land, and print the flight as JSON (each hover, the plans followed, the
    /// total AoI from the simulator's own packet ages).
    #[cfg(feature = "ros")]
    SimulateFlight(node::SimulateFlightArgs),
    /// Stand in for PX4 over uXRCE-DDS: a kinematic multicopter on the `/fmu/out` and
    /// `/fmu/in` topics of PX4 v1.18 (its message versions and QoS) that a node with
    /// `px4_bridge: offboard` flies; runs in real time until it has flown and landed, and prints
    /// what it flew as JSON.
    #[cfg(all(feature = "ros", feature = "px4"))]
    SimulatePx4(node::SimulatePx4Args),
    /// Stand in for a fleet of UAVs against a fleet node (`fleet` parameter): report the
    /// clusters of an instance to its namespace, fly every UAV's plan from /<uav>/plan in
    /// accelerated time, publish /<uav>/uav_state after each hover and every second, follow
    /// every replan, land, and print the flights as JSON.
    #[cfg(feature = "ros")]
    SimulateFleet(node::SimulateFleetArgs),
    /// Re-plan every plan of a node's MCAP recording from the inputs and parameters logged with
    /// it and compare with the logged plan. Exit 0 when all match; otherwise every difference
    /// and exit 4.
    Replay(recordings::ReplayArgs),
    /// Rescue a recording cut short (kill -9, power loss): copy every record up to the last
    /// complete chunk of IN into a new, finished MCAP file OUT.
    Recover(recordings::RecoverArgs),
    /// Write an instance as the planner models it: every cluster's candidate hover points with
    /// their hover times, the speed and the constants of the objective, as JSON (for outside
    /// solvers, whose tours `score` evaluates).
    Candidates(peer::CandidatesArgs),
    /// Evaluate a tour over an instance's candidates (`candidates` numbers them) with the
    /// planner's own objective: prints its total AoI and mission time as JSON.
    Score(peer::ScoreArgs),
    /// Compare strategies on seeded test sets; appends to a CSV (resuming an earlier run) and
    /// prints a Markdown summary. Instance i of size M is `gen --clusters M --seed (SEED + i)`.
    Bench(bench::BenchArgs),
    /// Compare fleet allocations (the search, the equal-count sweep baseline, the exact optimum
    /// for M <= 12) with K UAVs at the base; appends to a CSV (resuming) and prints a Markdown
    /// summary. Instance i of size M is `gen --clusters M --seed (SEED + i)`.
    BenchFleet(bench::BenchFleetArgs),
    /// Re-run the paper's section IV evaluation (Figs. 5-8, Table II, optimality gaps): one
    /// resumable CSV per experiment in OUT, then figures (SVG + PNG) and tables.md drawn from
    /// them. Instance i of size M is `gen --clusters M --seed (SEED + i)`.
    #[cfg(feature = "plots")]
    Evaluate(bench::EvaluateArgs),
}

fn main() -> ExitCode {
    // The DDS stack's log on stderr, off unless RUST_LOG asks for it (`RUST_LOG=rustdds=warn`).
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("off")).init();
    let outcome = match Cli::parse().command {
        Command::Gen(args) => gen::run(args),
        Command::Plan(args) => plan::run(args),
        Command::Export(args) => export::run(args),
        #[cfg(feature = "learned")]
        Command::Train(args) => train::run(*args),
        #[cfg(feature = "ros")]
        Command::Node(args) => node::run(args),
        #[cfg(feature = "ros")]
        Command::SimulateHeads(args) => node::simulate_heads(args),
        #[cfg(feature = "ros")]
        Command::SimulateFlight(args) => node::simulate_flight(args),
        #[cfg(all(feature = "ros", feature = "px4"))]
        Command::SimulatePx4(args) => node::simulate_px4(args),
        #[cfg(feature = "ros")]
        Command::SimulateFleet(args) => node::simulate_fleet(args),
        Command::Replay(args) => recordings::replay(args),
        Command::Recover(args) => recordings::recover(args),
        Command::Candidates(args) => peer::candidates(args),
        Command::Score(args) => peer::score(args),
        Command::Bench(args) => bench::bench(args),
        Command::BenchFleet(args) => bench::bench_fleet(args),
        #[cfg(feature = "plots")]
        Command::Evaluate(args) => bench::evaluate(args),
    };
    match outcome {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
