//! The `uav-aoi-planner` command: generate instances, plan flights, compare strategies.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::Context;
use clap::{Parser, Subcommand};
use uav_aoi_planner::benchmark::suite::{run_suite, SuiteConfig};
use uav_aoi_planner::benchmark::{self, BenchConfig};
use uav_aoi_planner::instance::InstanceDistribution;
use uav_aoi_planner::logging::{recover, replay};
use uav_aoi_planner::policy::training::{
    load_training_config, train, Architecture, TrainingConfig, TrainingRun,
};
use uav_aoi_planner::policy::{device_from_name, PointerConfig, PolicyConfig};
use uav_aoi_planner::progress::Progress;
use uav_aoi_planner::ros::args::RosArgs;
use uav_aoi_planner::ros::messages::Plan as PlanMessage;
use uav_aoi_planner::ros::node::{self, NodeSetup};
use uav_aoi_planner::ros::simulated_heads;
use uav_aoi_planner::{Instance, Params, PlanStatus, Planner, Strategy};

/// Plans AoI-minimal data-collection flights for a UAV over a clustered IoT network.
///
/// Instances are JSON: {"start": {"x": 0.0, "y": 0.0}, "clusters": [{"id": 7, "x": 1200.5,
/// "y": 330.0, "node_count": 15}, ...]} with metres in one planar map frame. Parameters (the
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
    Gen {
        /// Number of clusters M.
        #[arg(long)]
        clusters: usize,
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Give every cluster this many nodes instead of drawing them.
        #[arg(long)]
        node_count: Option<u32>,
        /// Output file (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Plan a flight over every cluster of an instance and write the plan as JSON.
    ///
    /// Exit status: 0 with a plan (also for an empty instance, status "no_clusters"); 3 when the
    /// SNR threshold cannot be met anywhere (status "infeasible", the plan is still written);
    /// 1 on bad input; 2 on bad command-line usage.
    Plan {
        /// Instance JSON file.
        #[arg(long)]
        instance: PathBuf,
        /// exact (optimal, M <= 13), ls (local search), ga or sa (the paper's baselines), or the
        /// transformer: greedy, sampling, beam, sampling-ls (sampling, then ls from the best
        /// sampled tour). Overrides the parameter file.
        #[arg(long)]
        strategy: Option<Strategy>,
        /// ROS 2 parameter file (default: built-in defaults).
        #[arg(long)]
        params_file: Option<PathBuf>,
        /// Seed of the strategy's random choices. Overrides the parameter file.
        #[arg(long)]
        seed: Option<u64>,
        /// W: tours sampled (sampling, sampling-ls) or beams kept (beam).
        #[arg(long)]
        width: Option<u32>,
        #[command(flatten)]
        model: ModelArgs,
        /// Output file (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Train the transformer by REINFORCE with a greedy-rollout baseline. Writes into OUT:
    /// training.json, validation.csv (one row per epoch), checkpoint/ (every epoch) and model/
    /// (the best policy so far, loadable with `plan --model OUT/model`).
    Train {
        /// Run folder.
        #[arg(long)]
        out: PathBuf,
        /// Continue the run in OUT from its last checkpoint, with its training.json (only
        /// --epochs, --learning-rate, --max-minutes and --device may change; training.json is
        /// rewritten with the new values).
        #[arg(long)]
        resume: bool,
        #[command(flatten)]
        training: TrainingArgs,
        /// Stop after the epoch that ends past this many minutes of this invocation.
        #[arg(long)]
        max_minutes: Option<f64>,
        /// cpu, or gpu in builds with --features gpu.
        #[arg(long, default_value = "cpu")]
        device: String,
        /// ROS 2 parameter file of the physical model (default: the paper's Table I).
        #[arg(long)]
        params_file: Option<PathBuf>,
    },
    /// Run the ROS 2 node: subscribes `cluster_reports`, publishes `plan`, serves `~/replan` and
    /// `~/clear`, in namespace /uav unless remapped. Takes ROS arguments:
    /// `node --ros-args -r __ns:=/uav3 -r __node:=NAME --params-file FILE -p NAME:=VALUE`.
    /// Honours ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY=1 and ROS_AUTOMATIC_DISCOVERY_RANGE. Stops
    /// cleanly on SIGINT and SIGTERM.
    Node {
        #[arg(
            trailing_var_arg = true,
            allow_hyphen_values = true,
            value_name = "ROS_ARGS"
        )]
        ros_args: Vec<String>,
    },
    /// Stand in for the ground network: publish the clusters of an instance (a file, or drawn
    /// like `gen`) as ClusterReports to a running node and print the plan it answers with.
    SimulateHeads {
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
    },
    /// Re-plan every plan of a node's MCAP recording from the inputs and parameters logged with
    /// it and compare with the logged plan. Exit 0 when all match; otherwise a diff and exit 4.
    Replay {
        /// An `.mcap` file of a recording folder.
        file: PathBuf,
    },
    /// Rescue a recording cut short (kill -9, power loss): copy every record up to the last
    /// complete chunk of IN into a new, finished MCAP file OUT.
    Recover { input: PathBuf, output: PathBuf },
    /// Compare strategies on seeded test sets; appends to a CSV (resuming an earlier run) and
    /// prints a Markdown summary. Instance i of size M is `gen --clusters M --seed (SEED + i)`.
    Bench {
        /// Comma-separated sizes M.
        #[arg(long, value_delimiter = ',', default_value = "10")]
        clusters: Vec<usize>,
        /// Instances per size.
        #[arg(long, default_value_t = 100)]
        instances: usize,
        #[arg(long, default_value_t = 1000)]
        seed: u64,
        /// Comma-separated strategies.
        #[arg(long, value_delimiter = ',', default_value = "exact,ls,ga,sa")]
        strategies: Vec<Strategy>,
        #[arg(long)]
        params_file: Option<PathBuf>,
        #[command(flatten)]
        model: ModelArgs,
        /// The CSV to append to.
        #[arg(long, default_value = "results/bench.csv")]
        csv: PathBuf,
    },
    /// Re-run the paper's section IV evaluation (Figs. 5-8, Table II, optimality gaps): one
    /// resumable CSV per experiment in OUT, then figures (SVG + PNG) and tables.md drawn from
    /// them. Instance i of size M is `gen --clusters M --seed (SEED + i)`.
    Evaluate {
        #[arg(long, default_value = "results/paper")]
        out: PathBuf,
        #[arg(long, default_value_t = 100)]
        instances: usize,
        #[arg(long, default_value_t = 1000)]
        seed: u64,
        /// A few small instances through the whole pipeline (what CI runs).
        #[arg(long)]
        quick: bool,
        /// Only redraw the figures and tables from the CSVs in OUT, planning nothing.
        #[arg(long)]
        plots_only: bool,
        #[arg(long)]
        params_file: Option<PathBuf>,
        #[command(flatten)]
        model: ModelArgs,
    },
}

#[derive(clap::Args)]
struct ModelArgs {
    /// A trained transformer folder (policy.json + policy.bpk); default: the shipped model.
    #[arg(long)]
    model: Option<PathBuf>,
    /// A trained pointer network folder for ptr-greedy / ptr-sampling; default: the shipped one.
    #[arg(long)]
    pointer_model: Option<PathBuf>,
    /// Where the networks run: cpu, or gpu in builds with --features gpu.
    #[arg(long)]
    device: Option<String>,
}

impl ModelArgs {
    fn apply(self, params: &mut Params) {
        if let Some(model) = self.model {
            params.model_path = model.display().to_string();
        }
        if let Some(model) = self.pointer_model {
            params.pointer_model_path = model.display().to_string();
        }
        if let Some(device) = self.device {
            params.policy_device = device;
        }
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ArchitectureArg {
    /// TWA*'s transformer, greedy-rollout baseline.
    Transformer,
    /// Ptr-A*'s LSTM pointer network, critic baseline.
    Pointer,
}

#[derive(clap::Args)]
struct TrainingArgs {
    #[arg(long, value_enum, default_value = "transformer")]
    architecture: ArchitectureArg,
    /// Comma-separated cluster counts of the training instances, cycled step by step.
    #[arg(long, value_delimiter = ',', default_value = "10")]
    clusters: Vec<usize>,
    /// Epochs in all (default 100); with --resume, the resumed run's count unless given.
    #[arg(long)]
    epochs: Option<usize>,
    #[arg(long, default_value_t = 100)]
    steps_per_epoch: usize,
    /// Instances per step.
    #[arg(long, default_value_t = 64)]
    batch: usize,
    /// Tours sampled per instance; they share the instance's baseline.
    #[arg(long, default_value_t = 8)]
    rollouts: usize,
    /// Adam's learning rate (default 3e-4); with --resume, the rate from the resumed epoch on.
    #[arg(long)]
    learning_rate: Option<f64>,
    #[arg(long, default_value_t = 1.0)]
    max_grad_norm: f64,
    #[arg(long, default_value_t = 512)]
    validation_instances: usize,
    #[arg(long, default_value_t = 10)]
    validation_clusters: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Width d of the model (the paper: 512).
    #[arg(long, default_value_t = 64)]
    d_model: usize,
    /// Encoder layers L (the paper: 6).
    #[arg(long, default_value_t = 3)]
    encoder_layers: usize,
    #[arg(long, default_value_t = 8)]
    heads: usize,
    #[arg(long, default_value_t = 256)]
    feed_forward: usize,
    /// Width of the pointer network's LSTMs and attention (Bello et al.: 128).
    #[arg(long, default_value_t = 128)]
    hidden: usize,
    /// Adam's learning rate for the pointer network's critic.
    #[arg(long, default_value_t = 1e-3)]
    critic_learning_rate: f64,
}

const DEFAULT_LEARNING_RATE: f64 = 3e-4;
const DEFAULT_EPOCHS: usize = 100;

impl TrainingArgs {
    fn config(&self, params: &Params) -> TrainingConfig {
        let candidates = (params.grid_cells_per_side * params.grid_cells_per_side) as usize;
        let policy = match self.architecture {
            ArchitectureArg::Transformer => Architecture::Transformer(
                PolicyConfig::new()
                    .with_candidates_per_cluster(candidates)
                    .with_d_model(self.d_model)
                    .with_encoder_layers(self.encoder_layers)
                    .with_heads(self.heads)
                    .with_feed_forward(self.feed_forward),
            ),
            ArchitectureArg::Pointer => Architecture::Pointer(
                PointerConfig::new()
                    .with_candidates_per_cluster(candidates)
                    .with_hidden(self.hidden),
            ),
        };
        TrainingConfig::new(policy, self.clusters.clone())
            .with_critic_learning_rate(self.critic_learning_rate)
            .with_epochs(self.epochs.unwrap_or(DEFAULT_EPOCHS))
            .with_steps_per_epoch(self.steps_per_epoch)
            .with_batch_instances(self.batch)
            .with_rollouts_per_instance(self.rollouts)
            .with_learning_rate(self.learning_rate.unwrap_or(DEFAULT_LEARNING_RATE))
            .with_max_grad_norm(self.max_grad_norm)
            .with_validation_instances(self.validation_instances)
            .with_validation_clusters(self.validation_clusters)
            .with_seed(self.seed)
    }
}

/// Exit status of `plan` when no hover point can meet the SNR threshold.
const EXIT_INFEASIBLE: u8 = 3;

/// Exit status of `replay` when a plan differs from its replay (or there was none to replay).
const EXIT_REPLAY_MISMATCH: u8 = 4;

/// A duration argument given in seconds: finite, >= 0, at most a year.
fn duration_arg(flag: &str, seconds: f64) -> anyhow::Result<std::time::Duration> {
    const YEAR_S: f64 = 365.25 * 86_400.0;
    (0.0..=YEAR_S)
        .contains(&seconds)
        .then(|| std::time::Duration::try_from_secs_f64(seconds).ok())
        .flatten()
        .with_context(|| format!("{flag}: {seconds} s must lie in [0, one year]"))
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Gen {
            clusters,
            seed,
            node_count,
            out,
        } => {
            let distribution = InstanceDistribution {
                fixed_node_count: node_count,
                ..InstanceDistribution::default()
            };
            let instance = distribution.generate(clusters, seed);
            write_output(out.as_deref(), &instance.to_json_pretty())?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Plan {
            instance,
            strategy,
            params_file,
            seed,
            width,
            model,
            out,
        } => {
            let mut params = load_params(params_file.as_deref())?;
            if let Some(strategy) = strategy {
                params.strategy = strategy.name().to_owned();
            }
            if let Some(seed) = seed {
                params.seed = seed;
            }
            if let Some(width) = width {
                match Strategy::from_name(&params.strategy) {
                    Ok(Strategy::Beam) => params.beam_width = width,
                    _ => params.sampling_width = width,
                }
            }
            model.apply(&mut params);
            params.validate()?;
            let instance_path = instance;
            let instance = Instance::from_json_file(&instance_path)?;
            instance
                .validate_extent(params.map_extent_m)
                .with_context(|| instance_path.display().to_string())?;
            let planner = Planner::new(params)?;
            let progress = Progress::stderr(planner.strategy().name(), 1);
            let plan = planner.plan(&instance, &progress)?;
            let json = serde_json::to_string_pretty(&plan).expect("a plan always serialises");
            write_output(out.as_deref(), &json)?;
            if plan.status == PlanStatus::Infeasible {
                eprintln!("{}", plan.reason.as_deref().unwrap_or("infeasible"));
                return Ok(ExitCode::from(EXIT_INFEASIBLE));
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Train {
            out,
            resume,
            training,
            max_minutes,
            device,
            params_file,
        } => {
            let params = load_params(params_file.as_deref())?;
            let config = if resume {
                let mut config = load_training_config(&out)?;
                if let Some(epochs) = training.epochs {
                    config.epochs = epochs;
                }
                if let Some(rate) = training.learning_rate {
                    config.learning_rate = rate;
                }
                config
            } else {
                training.config(&params)
            };
            let device = device_from_name(&device)?;
            let progress = Progress::stderr("train", 1);
            let run = TrainingRun {
                params: &params,
                folder: &out,
                device: &device,
                resume,
                time_limit: max_minutes
                    .map(|m| duration_arg("--max-minutes", m * 60.0))
                    .transpose()?,
                progress: &progress,
            };
            let reports = train(&config, &run)?;
            if let Some(last) = reports.last() {
                emit(&format!(
                    "{}: epoch {} done after {:.0} s; greedy validation mean {:.1} s{}\n",
                    out.display(),
                    last.epoch,
                    last.wall_s,
                    last.validation_mean_s,
                    last.validation_gap_percent
                        .map(|g| format!(" ({g:.2} % above the optimum)"))
                        .unwrap_or_default()
                ))?;
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Node { ros_args } => {
            let setup = NodeSetup::from_args(&RosArgs::parse(&ros_args)?)?;
            let shutdown = Arc::new(AtomicBool::new(false));
            for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
                signal_hook::flag::register(signal, Arc::clone(&shutdown))
                    .context("cannot install the signal handler")?;
            }
            node::run(setup, shutdown)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::SimulateHeads {
            instance,
            clusters,
            seed,
            namespace,
            frame_id,
            timeout_s,
        } => {
            let instance = match instance {
                Some(path) => Instance::from_json_file(&path)?,
                None => InstanceDistribution::default().generate(clusters, seed),
            };
            let timeout = duration_arg("--timeout-s", timeout_s)?;
            let plan = simulated_heads::report_and_wait(&instance, &namespace, &frame_id, timeout)?
                .with_context(|| {
                    format!("no plan from a node in {namespace} within {timeout_s} s")
                })?;
            emit(&plan_text(&plan))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Replay { file } => {
            let report = replay::replay(&file)?;
            let mut text: String = report
                .differences
                .iter()
                .map(|d| format!("{d}\n"))
                .collect();
            text.push_str(&format!(
                "{}: {} plans replayed, {} differ\n",
                file.display(),
                report.plans_checked,
                report.differences.len()
            ));
            emit(&text)?;
            Ok(
                if report.differences.is_empty() && report.plans_checked > 0 {
                    ExitCode::SUCCESS
                } else {
                    ExitCode::from(EXIT_REPLAY_MISMATCH)
                },
            )
        }
        Command::Recover { input, output } => {
            let recovered = recover::recover(&input, &output)?;
            emit(&format!(
                "{}: {} messages and {} metadata records recovered{}\n",
                output.display(),
                recovered.messages,
                recovered.metadata_records,
                match &recovered.cut_short_by {
                    Some(reason) => format!("; the input was cut short ({reason})"),
                    None => "; the input was complete".to_owned(),
                }
            ))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            clusters,
            instances,
            seed,
            strategies,
            params_file,
            model,
            csv,
        } => {
            let mut params = load_params(params_file.as_deref())?;
            model.apply(&mut params);
            params.validate()?;
            if let Some(dir) = csv.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("{}: cannot create", dir.display()))?;
            }
            let config = BenchConfig {
                cluster_counts: clusters,
                instances,
                seed,
                strategies,
                params,
                node_count: None,
            };
            let rows = benchmark::run(&config, &csv)?;
            emit(&benchmark::summary_table(&benchmark::summarize(&rows)))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Evaluate {
            out,
            instances,
            seed,
            quick,
            plots_only,
            params_file,
            model,
        } => {
            let mut params = load_params(params_file.as_deref())?;
            model.apply(&mut params);
            params.validate()?;
            let suite = SuiteConfig {
                out,
                instances,
                seed,
                quick,
                plots_only,
                params,
            };
            run_suite(&suite)?;
            emit(&format!(
                "{}: figures and tables.md written\n",
                suite.out.display()
            ))?;
            Ok(ExitCode::SUCCESS)
        }
    }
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

/// Writes to stdout; a reader that went away (`| head`) is not an error.
fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

fn load_params(path: Option<&Path>) -> anyhow::Result<Params> {
    Ok(match path {
        Some(path) => Params::from_yaml_file(path)?,
        None => Params::default(),
    })
}

fn write_output(path: Option<&Path>, text: &str) -> anyhow::Result<()> {
    match path {
        Some(path) => std::fs::write(path, format!("{text}\n"))
            .with_context(|| format!("{}: cannot write", path.display())),
        None => emit(&format!("{text}\n")),
    }
}
