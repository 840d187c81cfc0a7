//! REINFORCE with a baseline: the greedy-rollout baseline of the transformer (paper section
//! III-E, Kool et al.) or the learned critic of the pointer network (Ptr-A*, Bello et al.).
//!
//! Each step draws `batch_instances` fresh instances, samples `rollouts_per_instance` tours of
//! each (the encoder runs once per instance, so extra rollouts cost only decoding), and scores
//! every tour by its total AoI with optimal hover points (the layered DP; weighted A* with w = 1
//! gives the same points). The advantage is relative, `(cost - baseline) / baseline`, so
//! instances of any size weigh alike. Adam updates the policy after the gradient is clipped to a
//! global norm.
//!
//! - Greedy rollout (`Architecture::Transformer`): the baseline of an instance is the total AoI
//!   of the baseline policy's greedy tour. After every epoch the policy decodes a fixed
//!   validation set greedily; it becomes the new baseline when a one-sided paired t-test says it
//!   is better than the baseline at the configured significance.
//! - Critic (`Architecture::Pointer`): the baseline is the critic's estimate (`critic`), which
//!   learns by least squares on the log of the sampled costs with its own Adam.
//!
//! Every epoch ends with a checkpoint (policy, baseline, optimizers, counters) that `--resume`
//! continues from, a row in `validation.csv`, and the best policy so far in `model/`.
//!
//! Everything is seeded: the instances of step `s` come from ChaCha8 with the run's seed on
//! stream `2^32 + s` (disjoint from `gen`'s streams, which are the cluster counts), and the
//! sampling of step `s` continues that stream, so a resumed run draws what an unbroken run draws.

mod baseline;
mod clipping;
mod run_folder;
mod segments;
mod validation;

use baseline::{greedy_costs, Baseline, CriticBaseline, RolloutBaseline};
use clipping::clip_global_norm;
pub use run_folder::load_training_config;
use run_folder::{
    append_csv_row, folder_error, load_checkpoint, load_optimizer, prepare_fresh_folder,
    save_checkpoint, save_optimizer, save_training_config,
};
use validation::{exact_reference, validation_problems};

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use burn::config::Config;
use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::store::ModuleRecord;
use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::hover_selection::select_layered_dp;
use crate::instance::InstanceDistribution;
use crate::model::{Problem, ProblemError};
use crate::params::Params;
use crate::policy::critic::{reference_aoi_s, Critic};
use crate::policy::decoding::{rollout, Choice};
use crate::policy::features::FeatureBatch;
use crate::policy::model::PolicyConfig;
use crate::policy::network::{EncodedRows, NetworkConfig, TourNetwork};
use crate::policy::pointer::{PointerConfig, PointerNetwork};
use crate::policy::weights::{save_network, Trained};
use crate::policy::PolicyError;
use crate::progress::{Observer, Progress};
use crate::solvers::{ExactSolver, SolveContext, Solver};
use crate::statistics::paired_t_test_less;

/// First seed of the validation set (`gen --seed 900000 + i`), far from the benchmarks' seeds.
pub(crate) const VALIDATION_SEED: u64 = 900_000;

/// Training instances of step `s` use ChaCha8 stream `TRAINING_STREAM + s`.
const TRAINING_STREAM: u64 = 1 << 32;

/// Greedy validation decodes this many instances at a time.
const VALIDATION_BATCH: usize = 256;

/// The network to train, and with it the baseline.
#[derive(Config, Debug, PartialEq)]
#[non_exhaustive]
pub enum Architecture {
    /// TWA*: the transformer, with the greedy-rollout baseline.
    Transformer(PolicyConfig),
    /// Ptr-A*: the LSTM pointer network, with a critic as baseline.
    Pointer(PointerConfig),
    /// The pointer network with the transformer's greedy-rollout baseline: the ablation that
    /// tells the network from its baseline (`docs/POINTER.md`).
    PointerRollout(PointerConfig),
}

#[derive(Config, Debug)]
pub struct TrainingConfig {
    pub policy: Architecture,
    /// Cluster counts of the training instances, cycled step by step (all instances of one step
    /// have the same size).
    pub clusters: Vec<usize>,
    #[config(default = 64)]
    pub batch_instances: usize,
    #[config(default = 8)]
    pub rollouts_per_instance: usize,
    #[config(default = 100)]
    pub steps_per_epoch: usize,
    #[config(default = 100)]
    pub epochs: usize,
    #[config(default = 3e-4)]
    pub learning_rate: f64,
    /// The gradient is scaled down to this global L2 norm when it is longer.
    #[config(default = 1.0)]
    pub max_grad_norm: f64,
    #[config(default = 512)]
    pub validation_instances: usize,
    #[config(default = 10)]
    pub validation_clusters: usize,
    /// The greedy-rollout baseline is replaced when the paired t-test's p-value is below this.
    #[config(default = 0.05)]
    pub significance: f64,
    /// Adam's learning rate for the critic (architectures with a critic baseline).
    #[config(default = 1e-3)]
    pub critic_learning_rate: f64,
    /// The share of training instances (and of odd-numbered validation instances, when > 0)
    /// that are missions in progress: the UAV anywhere, up to `max_packets_on_board` packets
    /// on board (`InstanceDistribution::draw_uav_state`).
    #[config(default = 0.0)]
    pub mid_mission_fraction: f64,
    #[config(default = 300)]
    pub max_packets_on_board: u32,
    /// The share of training instances (and of every third validation instance, when > 0) that
    /// are stretches of a nearest-neighbour tour of a larger instance (`segments`): what
    /// re-construction asks the network to re-plan.
    #[config(default = 0.0)]
    pub segment_fraction: f64,
    /// Those larger instances have up to this many clusters.
    #[config(default = 200)]
    pub segment_source_max_clusters: usize,
    #[config(default = 0)]
    pub seed: u64,
}

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrainingError {
    #[error(transparent)]
    Policy(#[from] PolicyError),
    #[error("a training instance is not plannable with these parameters: {0}")]
    Problem(#[from] ProblemError),
    #[error("{path}: {reason}")]
    RunFolder { path: PathBuf, reason: String },
    #[error("invalid training configuration: {0}")]
    Config(String),
}

/// Counters that a resumed run continues from (`checkpoint/state.json`).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct TrainingState {
    epochs_done: usize,
    wall_s: f64,
    best_validation_s: f64,
}

/// One row of `validation.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct EpochReport {
    pub epoch: usize,
    pub steps: usize,
    pub wall_s: f64,
    pub train_cost_mean_s: f64,
    pub validation_mean_s: f64,
    pub validation_gap_percent: Option<f64>,
    pub baseline: BaselineVerdict,
}

/// What the baseline says about a validation: its own mean on the validation set (the greedy
/// baseline policy's, or the critic's estimate) and, for the greedy rollout, the t-test.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineVerdict {
    pub validation_mean_s: f64,
    pub p_value: Option<f64>,
    pub updated: Option<bool>,
}

/// One row of `validation.csv` (the header is its field names), at fixed precisions.
#[derive(serde::Serialize)]
struct ValidationRow {
    epoch: usize,
    steps: usize,
    wall_s: String,
    train_cost_mean_s: String,
    validation_greedy_mean_s: String,
    validation_gap_to_exact_percent: Option<String>,
    baseline_validation_mean_s: String,
    p_value: Option<String>,
    baseline_updated: Option<bool>,
}

impl From<&EpochReport> for ValidationRow {
    fn from(report: &EpochReport) -> Self {
        Self {
            epoch: report.epoch,
            steps: report.steps,
            wall_s: format!("{:.1}", report.wall_s),
            train_cost_mean_s: format!("{:.3}", report.train_cost_mean_s),
            validation_greedy_mean_s: format!("{:.3}", report.validation_mean_s),
            validation_gap_to_exact_percent: report
                .validation_gap_percent
                .map(|g| format!("{g:.3}")),
            baseline_validation_mean_s: format!("{:.3}", report.baseline.validation_mean_s),
            p_value: report.baseline.p_value.map(|p| format!("{p:.3e}")),
            baseline_updated: report.baseline.updated,
        }
    }
}

/// What `train` needs besides its configuration.
pub struct TrainingRun<'a> {
    pub params: &'a Params,
    pub folder: &'a Path,
    pub device: &'a Device,
    pub resume: bool,
    /// Stop after the epoch during which this much wall time (of this invocation) has passed.
    pub time_limit: Option<Duration>,
    pub progress: &'a dyn Observer,
}

/// Trains (or, with `resume`, continues training) and returns the reports of this invocation.
pub fn train(
    config: &TrainingConfig,
    run: &TrainingRun,
) -> Result<Vec<EpochReport>, TrainingError> {
    check_config(config)?;
    match &config.policy {
        Architecture::Transformer(network) => {
            train_with::<_, RolloutBaseline<PolicyConfig>>(config, network, run)
        }
        Architecture::Pointer(network) => train_with::<_, CriticBaseline>(config, network, run),
        Architecture::PointerRollout(network) => {
            train_with::<_, RolloutBaseline<PointerConfig>>(config, network, run)
        }
    }
}

/// Everything a training run shares with its baseline.
struct Setup<'a, C> {
    config: &'a TrainingConfig,
    network: &'a C,
    run: &'a TrainingRun<'a>,
    training_device: Device,
    validation: Vec<Problem>,
}

impl<C: NetworkConfig> Setup<'_, C> {
    fn validation(&self) -> Vec<&Problem> {
        self.validation.iter().collect()
    }

    fn features(
        &self,
        problems: &[&Problem],
        device: &Device,
    ) -> Result<FeatureBatch, PolicyError> {
        FeatureBatch::new(&self.network.feature_scales(), problems, device)
    }
}

// Long: the training loop as burn's examples write it, in one place: resume or start,
// then per epoch train, validate, checkpoint and report; the steps it calls are functions.
fn train_with<C: NetworkConfig, B: Baseline<C>>(
    config: &TrainingConfig,
    network: &C,
    run: &TrainingRun,
) -> Result<Vec<EpochReport>, TrainingError> {
    let folder = run.folder;
    let checkpoint = folder.join("checkpoint");
    let setup = Setup {
        config,
        network,
        run,
        training_device: run.device.clone().autodiff(),
        validation: validation_problems(config, run.params)?,
    };
    let (mut model, mut baseline, mut optimizer, mut state) = if run.resume {
        // A save interrupted between its two renames leaves the previous checkpoint.
        let saved = crate::atomic_file::existing_folder(&checkpoint).unwrap_or(checkpoint.clone());
        let (model, baseline, optimizer, mut state) = load_checkpoint::<C, B>(&setup, &saved)?;
        let saved = load_training_config(folder)?;
        if !same_validation_set(&saved, config) || saved.policy != config.policy {
            // A curriculum stage with a new validation set or decoding: the best so far was
            // measured on another one, so the first epoch of the stage sets it afresh.
            state.best_validation_s = f64::INFINITY;
        }
        save_training_config(config, folder)?;
        (model, baseline, optimizer, state)
    } else {
        prepare_fresh_folder(config, folder)?;
        let model = network.init_seeded(&setup.training_device, config.seed);
        let baseline = B::fresh(&setup, &model.valid())?;
        let state = TrainingState {
            epochs_done: 0,
            wall_s: 0.0,
            best_validation_s: f64::INFINITY,
        };
        (model, baseline, AdamConfig::new().init(), state)
    };
    let reference = exact_reference(config, &setup.validation(), run.params, run.progress);

    let started = Instant::now();
    let wall_at_start = state.wall_s;
    let mut reports = Vec::new();
    let total_steps = (config.epochs * config.steps_per_epoch) as u64;
    run.progress.reset("train", total_steps);
    run.progress
        .set_position((state.epochs_done * config.steps_per_epoch) as u64);
    for epoch in state.epochs_done..config.epochs {
        let mut cost_sum = 0.0;
        for step_in_epoch in 0..config.steps_per_epoch {
            let step = epoch * config.steps_per_epoch + step_in_epoch;
            let (updated, mean_cost) =
                train_step(&setup, step, model, &mut baseline, &mut optimizer)?;
            model = updated;
            cost_sum += mean_cost;
            run.progress.inc(1);
            run.progress.set_message(format!(
                "epoch {epoch}: mean AoI {:.0} s",
                cost_sum / (step_in_epoch + 1) as f64
            ));
        }

        let candidate = model.valid();
        let candidate_costs = greedy_costs(network, &candidate, &setup.validation(), run.device)?;
        let verdict = baseline.end_epoch(&setup, &candidate, &candidate_costs)?;
        let report = EpochReport {
            epoch,
            steps: (epoch + 1) * config.steps_per_epoch,
            wall_s: wall_at_start + started.elapsed().as_secs_f64(),
            train_cost_mean_s: cost_sum / config.steps_per_epoch as f64,
            validation_mean_s: mean(&candidate_costs),
            validation_gap_percent: reference
                .as_ref()
                .map(|optimum| 100.0 * (mean(&candidate_costs) / mean(optimum) - 1.0)),
            baseline: verdict,
        };
        if report.validation_mean_s < state.best_validation_s {
            state.best_validation_s = report.validation_mean_s;
            save_network(network, candidate, &folder.join("model"))?;
        }
        state.epochs_done = epoch + 1;
        state.wall_s = report.wall_s;
        append_csv_row(&folder.join("validation.csv"), &report)?;
        save_checkpoint(&setup, &checkpoint, &model, &baseline, &optimizer, &state)?;
        reports.push(report);
        if run
            .time_limit
            .is_some_and(|limit| started.elapsed() >= limit)
        {
            break;
        }
    }
    run.progress.finish();
    Ok(reports)
}

/// Whether two configurations validate on the same instances (`validation_problems`).
fn same_validation_set(a: &TrainingConfig, b: &TrainingConfig) -> bool {
    let segments =
        |c: &TrainingConfig| (c.segment_fraction > 0.0).then_some(c.segment_source_max_clusters);
    a.validation_instances == b.validation_instances
        && a.validation_clusters == b.validation_clusters
        && (a.mid_mission_fraction > 0.0) == (b.mid_mission_fraction > 0.0)
        && a.max_packets_on_board == b.max_packets_on_board
        && segments(a) == segments(b)
}

fn check_config(config: &TrainingConfig) -> Result<(), TrainingError> {
    let invalid = |reason: &str| Err(TrainingError::Config(reason.to_owned()));
    if config.clusters.is_empty() || config.clusters.contains(&0) {
        return invalid("`clusters` needs at least one size, each >= 1");
    }
    if config.batch_instances == 0 || config.rollouts_per_instance == 0 {
        return invalid("`batch_instances` and `rollouts_per_instance` must be >= 1");
    }
    if config.steps_per_epoch == 0 || config.validation_instances < 2 {
        return invalid("`steps_per_epoch` must be >= 1 and `validation_instances` >= 2");
    }
    if !(0.0..=1.0).contains(&config.mid_mission_fraction) {
        return invalid("`mid_mission_fraction` must lie in [0, 1]");
    }
    if !(0.0..=1.0).contains(&config.segment_fraction) {
        return invalid("`segment_fraction` must lie in [0, 1]");
    }
    if config.segment_source_max_clusters > segments::MAX_SOURCE_CLUSTERS {
        return invalid("`segment_source_max_clusters` must be at most 10000");
    }
    match &config.policy {
        Architecture::Transformer(policy) if policy.problem().is_some() => {
            invalid(policy.problem().unwrap_or_default())
        }
        Architecture::Pointer(pointer) | Architecture::PointerRollout(pointer)
            if pointer.hidden == 0 =>
        {
            invalid("`policy.hidden` must be >= 1")
        }
        _ => Ok(()),
    }
}

/// One REINFORCE update; returns the updated policy and the mean sampled cost (s).
fn train_step<C: NetworkConfig, B: Baseline<C>>(
    setup: &Setup<C>,
    step: usize,
    model: C::Network,
    baseline: &mut B,
    optimizer: &mut ModuleOptimizer,
) -> Result<(C::Network, f64), TrainingError> {
    let config = setup.config;
    let clusters = config.clusters[step % config.clusters.len()];
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    rng.set_stream(TRAINING_STREAM + step as u64);
    let distribution = InstanceDistribution::default();
    let problems = (0..config.batch_instances)
        .map(|_| {
            // Runs without segments draw exactly what they drew before them.
            if config.segment_fraction > 0.0 && rng.gen_bool(config.segment_fraction) {
                return segments::draw_segment(
                    clusters,
                    config.segment_source_max_clusters,
                    setup.run.params,
                    &mut rng,
                );
            }
            let mut instance = distribution.generate_with(clusters, &mut rng);
            // Runs without missions in progress draw exactly what they drew before them.
            if config.mid_mission_fraction > 0.0 && rng.gen_bool(config.mid_mission_fraction) {
                let state = distribution.draw_uav_state(config.max_packets_on_board, &mut rng);
                instance.uav = Some(state);
            }
            Problem::new(&instance, setup.run.params)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let problem_refs: Vec<&Problem> = problems.iter().collect();
    let features = setup.features(&problem_refs, &setup.training_device)?;
    let baseline_costs = baseline.costs(setup, &problem_refs, &features)?;

    let encoded = model.encode(features);
    let rollouts = config.rollouts_per_instance;
    let rows: Vec<usize> = (0..problems.len())
        .flat_map(|instance| std::iter::repeat_n(instance, rollouts))
        .collect();
    let sampled = rollout(
        &model,
        &encoded.with_rows_per_instance(rollouts),
        Choice::Sample(&mut rng),
        true,
    );
    let costs: Vec<f64> = sampled
        .orders
        .iter()
        .zip(&rows)
        .map(|(order, &instance)| select_layered_dp(&problems[instance], order).total_aoi_s)
        .collect();
    baseline.learn(setup, &costs);
    let advantages: Vec<f32> = costs
        .iter()
        .zip(&rows)
        .map(|(cost, &instance)| {
            ((cost - baseline_costs[instance]) / baseline_costs[instance]) as f32
        })
        .collect();
    let mean_cost = mean(&costs);
    let Some(log_likelihood) = sampled.log_likelihood else {
        // One-cluster instances leave nothing to choose and nothing to learn.
        return Ok((model, mean_cost));
    };
    let advantages = Tensor::<1>::from_data(
        TensorData::new(advantages, [rows.len()]),
        &setup.training_device,
    );
    let loss = (advantages * log_likelihood).mean();
    let gradients = GradientsParams::from_grads(loss.backward(), &model);
    let gradients = clip_global_norm(&model, gradients, config.max_grad_norm);
    let model = optimizer.step(config.learning_rate, model, gradients);
    Ok((model, mean_cost))
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

#[cfg(test)]
mod tests;
