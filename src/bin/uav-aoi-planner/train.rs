//! `train`: the transformer (REINFORCE, greedy-rollout baseline) or the pointer network
//! (actor-critic). Every option left out keeps `TrainingConfig`'s, `PolicyConfig`'s or
//! `PointerConfig`'s default, so the defaults live in one place.

use std::path::PathBuf;
use std::process::ExitCode;

use uav_aoi_planner::params::PolicyDevice;
use uav_aoi_planner::policy::training::{
    load_training_config, train, Architecture, TrainingConfig, TrainingRun,
};
use uav_aoi_planner::policy::{device, PointerConfig, PolicyConfig, ReadingOrder, References};
use uav_aoi_planner::progress::Progress;
use uav_aoi_planner::Params;

use crate::common::{duration_arg, emit, load_params, parse_device, parse_named};

#[derive(clap::Args)]
pub struct TrainArgs {
    /// Run folder.
    #[arg(long)]
    out: PathBuf,
    /// Continue the run in OUT from its last checkpoint, with its training.json (only
    /// --epochs, --learning-rate, --clusters, --validation-instances, --validation-clusters,
    /// --segment-fraction, --segment-source-max-clusters, --neighbourhood, --decoder-window,
    /// --max-minutes and --device may change: a curriculum widens the data or restricts the
    /// decoding as it goes, and a new validation set or decoding restarts the best model so
    /// far; training.json is rewritten with the new values).
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    training: TrainingArgs,
    /// Stop after the epoch that ends past this many minutes of this invocation.
    #[arg(long)]
    max_minutes: Option<f64>,
    /// cpu, or gpu in builds with --features gpu.
    #[arg(long, default_value = "cpu", value_parser = parse_device)]
    device: PolicyDevice,
    /// ROS 2 parameter file of the physical model (default: the paper's Table I).
    #[arg(long)]
    params_file: Option<PathBuf>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ArchitectureArg {
    /// TWA*'s transformer, greedy-rollout baseline.
    Transformer,
    /// Ptr-A*'s LSTM pointer network, critic baseline.
    Pointer,
    /// The pointer network with the greedy-rollout baseline (an ablation of the critic).
    PointerRollout,
}

#[derive(clap::Args)]
struct TrainingArgs {
    #[arg(long, value_enum, default_value = "transformer")]
    architecture: ArchitectureArg,
    /// Comma-separated cluster counts of the training instances, cycled step by step (default
    /// 10).
    #[arg(long, value_delimiter = ',')]
    clusters: Option<Vec<usize>>,
    /// Epochs in all (default 100); with --resume, the resumed run's count unless given.
    #[arg(long)]
    epochs: Option<usize>,
    /// Steps per epoch (default 100).
    #[arg(long)]
    steps_per_epoch: Option<usize>,
    /// Instances per step (default 64).
    #[arg(long)]
    batch: Option<usize>,
    /// Tours sampled per instance; they share the instance's baseline (default 8).
    #[arg(long)]
    rollouts: Option<usize>,
    /// Adam's learning rate (default 3e-4); with --resume, the rate from the resumed epoch on.
    #[arg(long)]
    learning_rate: Option<f64>,
    /// Gradient norm clip (default 1).
    #[arg(long)]
    max_grad_norm: Option<f64>,
    /// Validation instances (default 512).
    #[arg(long)]
    validation_instances: Option<usize>,
    /// Clusters of each validation instance (default 10).
    #[arg(long)]
    validation_clusters: Option<usize>,
    /// Seed of the initial weights and of every training instance (default 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Width d of the model (default 64; the paper: 512).
    #[arg(long)]
    d_model: Option<usize>,
    /// Encoder layers L (default 3; the paper: 6).
    #[arg(long)]
    encoder_layers: Option<usize>,
    /// Attention heads (default 8).
    #[arg(long)]
    heads: Option<usize>,
    /// Feed-forward width (default 256).
    #[arg(long)]
    feed_forward: Option<usize>,
    /// Width of the pointer network's LSTMs and attention (default 128, as Bello et al.).
    #[arg(long)]
    hidden: Option<usize>,
    /// The order the pointer network's encoder reads the clusters in: given (the default) or
    /// angle-around-start.
    #[arg(long, value_parser = parse_reading_order)]
    pointer_reading_order: Option<ReadingOrder>,
    /// What the pointer network's attention reads per cluster: encoder-states (the default),
    /// embeddings or encoder-states-plus-embeddings.
    #[arg(long, value_parser = parse_references)]
    pointer_references: Option<References>,
    /// Adam's learning rate for the pointer network's critic (default 1e-3).
    #[arg(long)]
    critic_learning_rate: Option<f64>,
    /// Share of training instances that are missions in progress (default 0); odd validation
    /// instances are too when it is > 0.
    #[arg(long)]
    mid_mission_fraction: Option<f64>,
    /// At most this many packets on board in those (default 300).
    #[arg(long)]
    max_packets_on_board: Option<u32>,
    /// Share of training instances that are stretches of a tour of a larger instance, what
    /// re-construction re-plans (default 0); every third validation instance is too when > 0.
    #[arg(long)]
    segment_fraction: Option<f64>,
    /// Those larger instances have up to this many clusters (default 200).
    #[arg(long)]
    segment_source_max_clusters: Option<usize>,
    /// Condition the transformer on the mission's state: its start token also reads the landing
    /// point and the packets on board, divided by this (e.g. 300).
    #[arg(long)]
    packets_on_board_scale: Option<f64>,
    /// Local decoding: each step of the transformer attends to and chooses among only this
    /// many open clusters nearest to where the UAV is.
    #[arg(long)]
    neighbourhood: Option<usize>,
    /// The transformer's decoder reads only the last this many tokens of the tour.
    #[arg(long)]
    decoder_window: Option<usize>,
}

fn parse_reading_order(name: &str) -> Result<ReadingOrder, String> {
    parse_named(name, "given or angle-around-start")
}

fn parse_references(name: &str) -> Result<References, String> {
    parse_named(
        name,
        "encoder-states, embeddings or encoder-states-plus-embeddings",
    )
}

/// `field = value` for every option that was given.
macro_rules! override_given {
    ($config:ident, $($field:ident <- $value:expr),+ $(,)?) => {
        $(if let Some(value) = $value {
            $config.$field = value;
        })+
    };
}

impl TrainingArgs {
    /// The transformer's local decoding, where given.
    fn set_decoding(&self, policy: &mut PolicyConfig) {
        if self.neighbourhood.is_some() {
            policy.neighbourhood = self.neighbourhood;
        }
        if self.decoder_window.is_some() {
            policy.decoder_window = self.decoder_window;
        }
    }

    fn config(&self, params: &Params) -> TrainingConfig {
        let candidates =
            (params.model.grid_cells_per_side * params.model.grid_cells_per_side) as usize;
        let policy = match self.architecture {
            ArchitectureArg::Transformer => {
                let mut policy = PolicyConfig::new().with_candidates_per_cluster(candidates);
                override_given!(policy,
                    d_model <- self.d_model,
                    encoder_layers <- self.encoder_layers,
                    heads <- self.heads,
                    feed_forward <- self.feed_forward,
                );
                policy.packets_on_board_scale = self.packets_on_board_scale;
                self.set_decoding(&mut policy);
                Architecture::Transformer(policy)
            }
            ArchitectureArg::Pointer | ArchitectureArg::PointerRollout => {
                let mut pointer = PointerConfig::new().with_candidates_per_cluster(candidates);
                override_given!(pointer, hidden <- self.hidden);
                pointer.reading_order = self.pointer_reading_order;
                pointer.references = self.pointer_references;
                match self.architecture {
                    ArchitectureArg::Pointer => Architecture::Pointer(pointer),
                    _ => Architecture::PointerRollout(pointer),
                }
            }
        };
        let clusters = self.clusters.clone().unwrap_or_else(|| vec![10]);
        let mut config = TrainingConfig::new(policy, clusters);
        override_given!(config,
            epochs <- self.epochs,
            steps_per_epoch <- self.steps_per_epoch,
            batch_instances <- self.batch,
            rollouts_per_instance <- self.rollouts,
            learning_rate <- self.learning_rate,
            max_grad_norm <- self.max_grad_norm,
            validation_instances <- self.validation_instances,
            validation_clusters <- self.validation_clusters,
            seed <- self.seed,
            critic_learning_rate <- self.critic_learning_rate,
            mid_mission_fraction <- self.mid_mission_fraction,
            max_packets_on_board <- self.max_packets_on_board,
            segment_fraction <- self.segment_fraction,
            segment_source_max_clusters <- self.segment_source_max_clusters,
        );
        config
    }
}

pub fn run(args: TrainArgs) -> anyhow::Result<ExitCode> {
    let params = load_params(args.params_file.as_deref())?;
    let config = if args.resume {
        let mut config = load_training_config(&args.out)?;
        override_given!(config,
            epochs <- args.training.epochs,
            learning_rate <- args.training.learning_rate,
            clusters <- args.training.clusters.clone(),
            validation_instances <- args.training.validation_instances,
            validation_clusters <- args.training.validation_clusters,
            segment_fraction <- args.training.segment_fraction,
            segment_source_max_clusters <- args.training.segment_source_max_clusters,
        );
        if let Architecture::Transformer(policy) = &mut config.policy {
            args.training.set_decoding(policy);
        }
        config
    } else {
        args.training.config(&params)
    };
    let device = device(args.device)?;
    let progress = Progress::stderr("train", 1);
    let run = TrainingRun {
        params: &params,
        folder: &args.out,
        device: &device,
        resume: args.resume,
        time_limit: args
            .max_minutes
            .map(|m| duration_arg("--max-minutes", m * 60.0))
            .transpose()?,
        progress: &progress,
    };
    let reports = train(&config, &run)?;
    if let Some(last) = reports.last() {
        emit(&format!(
            "{}: epoch {} done after {:.0} s; greedy validation mean {:.1} s{}\n",
            args.out.display(),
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
