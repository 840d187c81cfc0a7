//! REINFORCE with a greedy-rollout baseline (paper section III-E, Kool et al.).
//!
//! Each step draws `batch_instances` fresh instances, samples `rollouts_per_instance` tours of
//! each (the encoder runs once per instance, so extra rollouts cost only decoding), and scores
//! every tour by its total AoI with optimal hover points (the layered DP; weighted A* with w = 1
//! gives the same points). The baseline of an instance is the total AoI of the baseline policy's
//! greedy tour; the advantage is relative, `(cost - baseline) / baseline`, so instances of any
//! size weigh alike. Adam updates the policy after the gradient is clipped to a global norm.
//!
//! After every epoch the policy decodes a fixed validation set greedily; it becomes the new
//! baseline when a one-sided paired t-test says it is better than the baseline at the configured
//! significance. Every epoch ends with a checkpoint (policy, baseline, optimizer, counters) that
//! `--resume` continues from, a row in `validation.csv`, and the best policy so far in `model/`.
//!
//! Everything is seeded: the instances of step `s` come from ChaCha8 with the run's seed on
//! stream `2^32 + s` (disjoint from `gen`'s streams, which are the cluster counts), and the
//! sampling of step `s` continues that stream, so a resumed run draws what an unbroken run draws.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use burn::config::Config;
use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::decoding::{rollout, Choice};
use super::features::FeatureBatch;
use super::model::{Policy, PolicyConfig};
use super::weights::{save_policy, TrainedPolicy};
use super::PolicyError;
use crate::hover_selection::select_layered_dp;
use crate::instance::InstanceDistribution;
use crate::model::{Problem, ProblemError};
use crate::params::Params;
use crate::progress::Progress;
use crate::solvers::{ExactSolver, SolveContext, Solver};
use crate::statistics::paired_t_test_less;

/// First seed of the validation set (`gen --seed 900000 + i`), far from the benchmarks' seeds.
pub const VALIDATION_SEED: u64 = 900_000;

/// Training instances of step `s` use ChaCha8 stream `TRAINING_STREAM + s`.
const TRAINING_STREAM: u64 = 1 << 32;

/// Greedy validation decodes this many instances at a time.
const VALIDATION_BATCH: usize = 256;

#[derive(Config, Debug)]
pub struct TrainingConfig {
    pub policy: PolicyConfig,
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
    /// The baseline is replaced when the paired t-test's p-value is below this.
    #[config(default = 0.05)]
    pub significance: f64,
    #[config(default = 0)]
    pub seed: u64,
}

#[derive(Debug, thiserror::Error)]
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
    pub baseline_validation_mean_s: f64,
    pub p_value: f64,
    pub baseline_updated: bool,
}

const CSV_HEADER: &str = "epoch,steps,wall_s,train_cost_mean_s,validation_greedy_mean_s,\
validation_gap_to_exact_percent,baseline_validation_mean_s,p_value,baseline_updated";

impl EpochReport {
    fn csv_row(&self) -> String {
        format!(
            "{},{},{:.1},{:.3},{:.3},{},{:.3},{:.3e},{}",
            self.epoch,
            self.steps,
            self.wall_s,
            self.train_cost_mean_s,
            self.validation_mean_s,
            self.validation_gap_percent
                .map(|g| format!("{g:.3}"))
                .unwrap_or_default(),
            self.baseline_validation_mean_s,
            self.p_value,
            self.baseline_updated
        )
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
    pub progress: &'a Progress,
}

/// Trains (or, with `resume`, continues training) and returns the reports of this invocation.
pub fn train(
    config: &TrainingConfig,
    run: &TrainingRun,
) -> Result<Vec<EpochReport>, TrainingError> {
    check_config(config)?;
    let folder = run.folder;
    let checkpoint = folder.join("checkpoint");
    let training_device = run.device.clone().autodiff();
    let (mut model, mut baseline, mut optimizer, mut state) = if run.resume {
        load_checkpoint(config, &checkpoint, run.device, &training_device)?
    } else {
        prepare_fresh_folder(config, folder)?;
        let model = config.policy.init_seeded(&training_device, config.seed);
        let baseline = model.valid();
        let state = TrainingState {
            epochs_done: 0,
            wall_s: 0.0,
            best_validation_s: f64::INFINITY,
        };
        (model, baseline, AdamConfig::new().init(), state)
    };

    let validation_set = validation_problems(config, run.params)?;
    let validation: Vec<&Problem> = validation_set.iter().collect();
    let reference = exact_reference(config, &validation, run.params, run.progress);
    let mut baseline_costs = greedy_costs(&config.policy, &baseline, &validation, run.device)?;

    let started = Instant::now();
    let wall_at_start = state.wall_s;
    let distribution = InstanceDistribution::default();
    let mut reports = Vec::new();
    let total_steps = (config.epochs * config.steps_per_epoch) as u64;
    run.progress.reset("train", total_steps);
    run.progress
        .set_position((state.epochs_done * config.steps_per_epoch) as u64);
    for epoch in state.epochs_done..config.epochs {
        let mut cost_sum = 0.0;
        for step_in_epoch in 0..config.steps_per_epoch {
            let step = epoch * config.steps_per_epoch + step_in_epoch;
            let (updated, mean_cost) = train_step(
                config,
                run,
                &distribution,
                step,
                model,
                &baseline,
                &mut optimizer,
            )?;
            model = updated;
            cost_sum += mean_cost;
            run.progress.inc(1);
            run.progress.set_message(format!(
                "epoch {epoch}: mean AoI {:.0} s",
                cost_sum / (step_in_epoch + 1) as f64
            ));
        }

        let candidate = model.valid();
        let candidate_costs = greedy_costs(&config.policy, &candidate, &validation, run.device)?;
        let p_value = paired_t_test_less(&candidate_costs, &baseline_costs);
        let baseline_updated =
            p_value < config.significance && mean(&candidate_costs) < mean(&baseline_costs);
        let report = EpochReport {
            epoch,
            steps: (epoch + 1) * config.steps_per_epoch,
            wall_s: wall_at_start + started.elapsed().as_secs_f64(),
            train_cost_mean_s: cost_sum / config.steps_per_epoch as f64,
            validation_mean_s: mean(&candidate_costs),
            validation_gap_percent: reference
                .as_ref()
                .map(|optimum| 100.0 * (mean(&candidate_costs) / mean(optimum) - 1.0)),
            baseline_validation_mean_s: mean(&baseline_costs),
            p_value,
            baseline_updated,
        };
        if baseline_updated {
            baseline = candidate.clone();
            baseline_costs = candidate_costs;
        }
        if report.validation_mean_s < state.best_validation_s {
            state.best_validation_s = report.validation_mean_s;
            save_policy(&config.policy, candidate, &folder.join("model"))?;
        }
        state.epochs_done = epoch + 1;
        state.wall_s = report.wall_s;
        append_csv_row(&folder.join("validation.csv"), &report)?;
        save_checkpoint(config, &checkpoint, &model, &baseline, &optimizer, &state)?;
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
    if config.policy.d_model % config.policy.heads != 0 {
        return invalid("`policy.d_model` must be a multiple of `policy.heads`");
    }
    Ok(())
}

/// One REINFORCE update; returns the updated policy and the mean sampled cost (s).
fn train_step(
    config: &TrainingConfig,
    run: &TrainingRun,
    distribution: &InstanceDistribution,
    step: usize,
    model: Policy,
    baseline: &Policy,
    optimizer: &mut ModuleOptimizer,
) -> Result<(Policy, f64), TrainingError> {
    let clusters = config.clusters[step % config.clusters.len()];
    let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
    rng.set_stream(TRAINING_STREAM + step as u64);
    let problems = (0..config.batch_instances)
        .map(|_| Problem::new(&distribution.generate_with(clusters, &mut rng), run.params))
        .collect::<Result<Vec<_>, _>>()?;
    let problem_refs: Vec<&Problem> = problems.iter().collect();
    let baseline_costs = greedy_costs(&config.policy, baseline, &problem_refs, run.device)?;

    let training_device = run.device.clone().autodiff();
    let features = FeatureBatch::new(&config.policy, &problem_refs, &training_device)?;
    let encoded = model.encode(features.clusters, features.start);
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
    let advantages =
        Tensor::<1>::from_data(TensorData::new(advantages, [rows.len()]), &training_device);
    let loss = (advantages * log_likelihood).mean();
    let gradients = GradientsParams::from_grads(loss.backward(), &model);
    let gradients = clip_global_norm(&model, gradients, config.max_grad_norm);
    let model = optimizer.step(config.learning_rate, model, gradients);
    Ok((model, mean_cost))
}

/// Total AoI (optimal hover points) of the greedy tour of `policy` on each problem.
fn greedy_costs(
    config: &PolicyConfig,
    policy: &Policy,
    problems: &[&Problem],
    device: &Device,
) -> Result<Vec<f64>, TrainingError> {
    let mut costs = Vec::with_capacity(problems.len());
    for chunk in problems.chunks(VALIDATION_BATCH) {
        let features = FeatureBatch::new(config, chunk, device)?;
        let encoded = policy.encode(features.clusters, features.start);
        let orders = rollout(policy, &encoded, Choice::Greedy, false).orders;
        costs.extend(
            orders
                .iter()
                .zip(chunk)
                .map(|(order, problem)| select_layered_dp(problem, order).total_aoi_s),
        );
    }
    Ok(costs)
}

fn validation_problems(
    config: &TrainingConfig,
    params: &Params,
) -> Result<Vec<Problem>, TrainingError> {
    let distribution = InstanceDistribution::default();
    (0..config.validation_instances as u64)
        .map(|i| {
            let instance = distribution.generate(config.validation_clusters, VALIDATION_SEED + i);
            Ok(Problem::new(&instance, params)?)
        })
        .collect()
}

/// The optimal total AoI of every validation instance, where `exact` can afford it.
fn exact_reference(
    config: &TrainingConfig,
    validation: &[&Problem],
    params: &Params,
    progress: &Progress,
) -> Option<Vec<f64>> {
    if config.validation_clusters > 12 {
        return None;
    }
    let solver = ExactSolver {
        max_clusters: params.exact_max_clusters,
    };
    let hidden = Progress::hidden();
    progress.reset("exact reference", validation.len() as u64);
    validation
        .iter()
        .map(|problem| {
            let mut context = SolveContext::new(params, &hidden);
            let tour = solver.solve(problem, &mut context).ok()?;
            progress.inc(1);
            Some(tour.total_aoi_s(problem))
        })
        .collect()
}

struct GlobalNorm<'a> {
    gradients: &'a GradientsParams,
    squared: f64,
}

impl ModuleVisitor for GlobalNorm<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(gradient) = self.gradients.get::<D>(param.id) {
            self.squared += f64::from(gradient.powi_scalar(2).sum().into_scalar::<f32>());
        }
    }
}

struct Rescale {
    gradients: GradientsParams,
    factor: f64,
}

impl ModuleVisitor for Rescale {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(gradient) = self.gradients.remove::<D>(param.id) {
            self.gradients
                .register(param.id, gradient.mul_scalar(self.factor));
        }
    }
}

/// Scales all gradients together so that their joint L2 norm is at most `max_norm` (burn's
/// `GradientClipping::Norm` clips each tensor on its own).
fn clip_global_norm(model: &Policy, gradients: GradientsParams, max_norm: f64) -> GradientsParams {
    let mut norm = GlobalNorm {
        gradients: &gradients,
        squared: 0.0,
    };
    model.visit(&mut norm);
    let length = norm.squared.sqrt();
    if length <= max_norm || !length.is_finite() {
        return gradients;
    }
    let mut rescale = Rescale {
        gradients,
        factor: max_norm / length,
    };
    model.visit(&mut rescale);
    rescale.gradients
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

fn folder_error(path: &Path, reason: impl std::fmt::Display) -> TrainingError {
    TrainingError::RunFolder {
        path: path.to_owned(),
        reason: reason.to_string(),
    }
}

fn prepare_fresh_folder(config: &TrainingConfig, folder: &Path) -> Result<(), TrainingError> {
    if folder.join("checkpoint").exists() {
        return Err(folder_error(
            folder,
            "holds a checkpoint already: pass --resume to continue it, or choose a new folder",
        ));
    }
    std::fs::create_dir_all(folder).map_err(|e| folder_error(folder, e))?;
    let config_path = folder.join("training.json");
    config
        .save(&config_path)
        .map_err(|e| folder_error(&config_path, e))?;
    let csv = folder.join("validation.csv");
    std::fs::write(&csv, format!("{CSV_HEADER}\n")).map_err(|e| folder_error(&csv, e))
}

fn append_csv_row(path: &Path, report: &EpochReport) -> Result<(), TrainingError> {
    let mut file = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| folder_error(path, e))?;
    writeln!(file, "{}", report.csv_row()).map_err(|e| folder_error(path, e))
}

fn save_checkpoint(
    config: &TrainingConfig,
    checkpoint: &Path,
    model: &Policy,
    baseline: &Policy,
    optimizer: &ModuleOptimizer,
    state: &TrainingState,
) -> Result<(), TrainingError> {
    // Written beside and renamed into place, so a run killed mid-save keeps the last checkpoint.
    let staging = checkpoint.with_extension("partial");
    let _ = std::fs::remove_dir_all(&staging);
    save_policy(&config.policy, model.clone(), &staging)?;
    save_policy(&config.policy, baseline.clone(), &staging.join("baseline"))?;
    let optimizer_path = staging.join("optimizer.bpk");
    optimizer
        .save(&optimizer_path)
        .map_err(|e| folder_error(&optimizer_path, e))?;
    let state_path = staging.join("state.json");
    let json = serde_json::to_string_pretty(state).expect("the state always serialises");
    std::fs::write(&state_path, json).map_err(|e| folder_error(&state_path, e))?;
    let _ = std::fs::remove_dir_all(checkpoint);
    std::fs::rename(&staging, checkpoint).map_err(|e| folder_error(checkpoint, e))
}

type Restored = (Policy, Policy, ModuleOptimizer, TrainingState);

fn load_checkpoint(
    config: &TrainingConfig,
    checkpoint: &Path,
    device: &Device,
    training_device: &Device,
) -> Result<Restored, TrainingError> {
    let trained = TrainedPolicy::load(checkpoint, training_device)?;
    if trained.config != config.policy {
        return Err(folder_error(
            checkpoint,
            "its policy configuration differs from the run's training.json",
        ));
    }
    let baseline = TrainedPolicy::load(&checkpoint.join("baseline"), device)?.policy;
    let optimizer_path = checkpoint.join("optimizer.bpk");
    let optimizer = AdamConfig::new()
        .init()
        .load(&optimizer_path)
        .map_err(|e| folder_error(&optimizer_path, e))?;
    let state_path = checkpoint.join("state.json");
    let text = std::fs::read_to_string(&state_path).map_err(|e| folder_error(&state_path, e))?;
    let state = serde_json::from_str(&text).map_err(|e| folder_error(&state_path, e))?;
    Ok((trained.policy, baseline, optimizer, state))
}

/// Reads a run's `training.json` (what `--resume` continues).
pub fn load_training_config(folder: &Path) -> Result<TrainingConfig, TrainingError> {
    let path = folder.join("training.json");
    TrainingConfig::load(&path).map_err(|e| folder_error(&path, e))
}

#[cfg(test)]
mod tests {
    use super::super::tests::tiny_config;
    use super::*;

    fn quick_config(epochs: usize) -> TrainingConfig {
        TrainingConfig::new(tiny_config(), vec![6])
            .with_epochs(epochs)
            .with_steps_per_epoch(8)
            .with_batch_instances(16)
            .with_rollouts_per_instance(4)
            .with_learning_rate(2e-3)
            .with_validation_instances(48)
            .with_validation_clusters(6)
            .with_seed(3)
    }

    fn train_in(folder: &Path, config: &TrainingConfig, resume: bool) -> Vec<EpochReport> {
        let params = Params::default();
        let progress = Progress::hidden();
        let run = TrainingRun {
            params: &params,
            folder,
            device: &Device::flex(),
            resume,
            time_limit: None,
            progress: &progress,
        };
        train(config, &run).unwrap()
    }

    #[test]
    fn a_short_run_lowers_the_validation_aoi() {
        let folder = tempfile::tempdir().unwrap();
        let reports = train_in(folder.path(), &quick_config(4), false);
        let untrained = reports[0].baseline_validation_mean_s;
        let best = reports
            .iter()
            .map(|r| r.validation_mean_s)
            .fold(f64::INFINITY, f64::min);
        assert!(best < 0.97 * untrained, "{untrained} -> {best}");
        assert!(reports
            .iter()
            .all(|r| r.validation_gap_percent.unwrap() >= -1e-9));
        let csv = std::fs::read_to_string(folder.path().join("validation.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 4);
        let model = TrainedPolicy::load(&folder.path().join("model"), &Device::flex()).unwrap();
        assert_eq!(model.config, tiny_config());
    }

    #[test]
    fn a_resumed_run_continues_exactly_like_an_unbroken_one() {
        let unbroken = tempfile::tempdir().unwrap();
        let expected = train_in(unbroken.path(), &quick_config(3), false);
        let broken = tempfile::tempdir().unwrap();
        train_in(broken.path(), &quick_config(2), false);
        let err = {
            let params = Params::default();
            let progress = Progress::hidden();
            let run = TrainingRun {
                params: &params,
                folder: broken.path(),
                device: &Device::flex(),
                resume: false,
                time_limit: None,
                progress: &progress,
            };
            train(&quick_config(3), &run).unwrap_err().to_string()
        };
        assert!(err.contains("--resume"), "{err}");
        let resumed = train_in(broken.path(), &quick_config(3), true);
        assert_eq!(resumed.len(), 1);
        let (last, again) = (&expected[2], &resumed[0]);
        assert_eq!(again.epoch, 2);
        assert_eq!(again.train_cost_mean_s, last.train_cost_mean_s);
        assert_eq!(again.validation_mean_s, last.validation_mean_s);
        assert_eq!(
            again.baseline_validation_mean_s,
            last.baseline_validation_mean_s
        );
    }
}
