//! The baselines a REINFORCE step subtracts: the greedy rollout of a frozen copy of the policy
//! (the transformer, as the paper) and a learned critic (the pointer network, as Bello et al.).

use super::*;

/// How a training step gets its baseline costs, and how the baseline learns and is saved.
pub(super) trait Baseline<C: NetworkConfig>: Sized {
    fn fresh(setup: &Setup<C>, initial_policy: &C::Network) -> Result<Self, TrainingError>;
    fn load(setup: &Setup<C>, checkpoint: &Path) -> Result<Self, TrainingError>;
    fn save(&self, setup: &Setup<C>, staging: &Path) -> Result<(), TrainingError>;
    /// The baseline cost (s) of each problem of a step; `features` are theirs on the training
    /// device.
    fn costs(
        &mut self,
        setup: &Setup<C>,
        problems: &[&Problem],
        features: &FeatureBatch,
    ) -> Result<Vec<f64>, TrainingError>;
    /// Learns from the sampled costs of the step `costs` was last asked for (the rollouts of
    /// one problem consecutive).
    fn learn(&mut self, setup: &Setup<C>, sampled_costs: &[f64]);
    /// After the epoch's greedy validation of `candidate`, which scored `candidate_costs`.
    fn end_epoch(
        &mut self,
        setup: &Setup<C>,
        candidate: &C::Network,
        candidate_costs: &[f64],
    ) -> Result<BaselineVerdict, TrainingError>;
}

/// Total AoI (optimal hover points) of the greedy tour of `policy` on each problem.
pub(super) fn greedy_costs<C: NetworkConfig>(
    config: &C,
    policy: &C::Network,
    problems: &[&Problem],
    device: &Device,
) -> Result<Vec<f64>, TrainingError> {
    let mut costs = Vec::with_capacity(problems.len());
    for chunk in problems.chunks(VALIDATION_BATCH) {
        let features = FeatureBatch::new(&config.feature_scales(), chunk, device)?;
        let encoded = policy.encode(features);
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

/// The greedy tours of a frozen copy of the policy, replaced when the policy is significantly
/// better on the validation set.
pub(super) struct RolloutBaseline<C: NetworkConfig> {
    policy: C::Network,
    validation_costs: Vec<f64>,
}

impl<C: NetworkConfig> Baseline<C> for RolloutBaseline<C> {
    fn fresh(setup: &Setup<C>, initial_policy: &C::Network) -> Result<Self, TrainingError> {
        let validation_costs = greedy_costs(
            setup.network,
            initial_policy,
            &setup.validation(),
            setup.run.device,
        )?;
        Ok(Self {
            policy: initial_policy.clone(),
            validation_costs,
        })
    }

    fn load(setup: &Setup<C>, checkpoint: &Path) -> Result<Self, TrainingError> {
        let folder = checkpoint.join("baseline");
        let policy = Trained::<C>::load_as(&folder, setup.network, setup.run.device)?.network;
        Self::fresh(setup, &policy)
    }

    fn save(&self, setup: &Setup<C>, staging: &Path) -> Result<(), TrainingError> {
        Ok(save_network(
            setup.network,
            self.policy.clone(),
            &staging.join("baseline"),
        )?)
    }

    fn costs(
        &mut self,
        setup: &Setup<C>,
        problems: &[&Problem],
        _features: &FeatureBatch,
    ) -> Result<Vec<f64>, TrainingError> {
        greedy_costs(setup.network, &self.policy, problems, setup.run.device)
    }

    fn learn(&mut self, _setup: &Setup<C>, _sampled_costs: &[f64]) {}

    fn end_epoch(
        &mut self,
        setup: &Setup<C>,
        candidate: &C::Network,
        candidate_costs: &[f64],
    ) -> Result<BaselineVerdict, TrainingError> {
        let p_value = paired_t_test_less(candidate_costs, &self.validation_costs);
        let updated = p_value < setup.config.significance
            && mean(candidate_costs) < mean(&self.validation_costs);
        let verdict = BaselineVerdict {
            validation_mean_s: mean(&self.validation_costs),
            p_value: Some(p_value),
            updated: Some(updated),
        };
        if updated {
            self.policy = candidate.clone();
            self.validation_costs = candidate_costs.to_vec();
        }
        Ok(verdict)
    }
}

/// The critic (on the training device) with its optimizer, and what the last step predicted.
pub(super) struct CriticBaseline {
    critic: Critic,
    optimizer: ModuleOptimizer,
    /// The last step's predictions (`[instances]`, with their graph) and reference AoIs (s).
    pending: Option<(Tensor<1>, Vec<f64>)>,
}

pub(super) const CRITIC_WEIGHTS_FILE: &str = "critic.bpk";
pub(super) const CRITIC_OPTIMIZER_FILE: &str = "critic_optimizer.bpk";

impl CriticBaseline {
    /// The critic's estimate (s) for each problem, and its raw predictions.
    fn estimate(
        critic: &Critic,
        problems: &[&Problem],
        features: FeatureBatch,
    ) -> (Vec<f64>, Tensor<1>, Vec<f64>) {
        let references: Vec<f64> = problems.iter().map(|p| reference_aoi_s(p)).collect();
        let predictions = critic.forward(features);
        let host: Vec<f32> = predictions
            .clone()
            .into_data()
            .try_to_vec()
            .expect("the critic computes in f32 on every backend");
        let estimates = host
            .iter()
            .zip(&references)
            .map(|(&log_ratio, reference)| reference * f64::from(log_ratio).exp())
            .collect();
        (estimates, predictions, references)
    }
}

impl Baseline<PointerConfig> for CriticBaseline {
    fn fresh(
        setup: &Setup<PointerConfig>,
        _initial: &PointerNetwork,
    ) -> Result<Self, TrainingError> {
        let seed = setup.config.seed.wrapping_add(1);
        Ok(Self {
            critic: Critic::new(setup.network, &setup.training_device, seed),
            optimizer: AdamConfig::new().init(),
            pending: None,
        })
    }

    fn load(setup: &Setup<PointerConfig>, checkpoint: &Path) -> Result<Self, TrainingError> {
        let weights = checkpoint.join(CRITIC_WEIGHTS_FILE);
        let record = ModuleRecord::load(&weights).map_err(|e| folder_error(&weights, e))?;
        let critic = Critic::new(setup.network, &setup.training_device, 0)
            .try_load_record(record)
            .map_err(|e| folder_error(&weights, e))?;
        Ok(Self {
            critic,
            optimizer: load_optimizer(&checkpoint.join(CRITIC_OPTIMIZER_FILE))?,
            pending: None,
        })
    }

    fn save(&self, _setup: &Setup<PointerConfig>, staging: &Path) -> Result<(), TrainingError> {
        let weights = staging.join(CRITIC_WEIGHTS_FILE);
        self.critic
            .clone()
            .save_file(&weights)
            .map_err(|e| folder_error(&weights, e))?;
        save_optimizer(&self.optimizer, &staging.join(CRITIC_OPTIMIZER_FILE))
    }

    fn costs(
        &mut self,
        _setup: &Setup<PointerConfig>,
        problems: &[&Problem],
        features: &FeatureBatch,
    ) -> Result<Vec<f64>, TrainingError> {
        let (estimates, predictions, references) =
            Self::estimate(&self.critic, problems, features.clone());
        self.pending = Some((predictions, references));
        Ok(estimates)
    }

    fn learn(&mut self, setup: &Setup<PointerConfig>, sampled_costs: &[f64]) {
        let Some((predictions, references)) = self.pending.take() else {
            return;
        };
        let rollouts = sampled_costs.len() / references.len();
        let targets: Vec<f32> = sampled_costs
            .chunks(rollouts)
            .zip(&references)
            .map(|(costs, reference)| {
                (costs.iter().map(|c| (c / reference).ln()).sum::<f64>() / rollouts as f64) as f32
            })
            .collect();
        let targets = Tensor::<1>::from_data(
            TensorData::new(targets, [references.len()]),
            &setup.training_device,
        );
        let loss = (predictions - targets).powi_scalar(2).mean();
        let gradients = GradientsParams::from_grads(loss.backward(), &self.critic);
        let gradients = clip_global_norm(&self.critic, gradients, setup.config.max_grad_norm);
        self.critic = self.optimizer.step(
            setup.config.critic_learning_rate,
            self.critic.clone(),
            gradients,
        );
    }

    fn end_epoch(
        &mut self,
        setup: &Setup<PointerConfig>,
        _candidate: &PointerNetwork,
        _candidate_costs: &[f64],
    ) -> Result<BaselineVerdict, TrainingError> {
        let validation = setup.validation();
        let mut estimates = Vec::with_capacity(validation.len());
        let critic = self.critic.valid();
        for chunk in validation.chunks(VALIDATION_BATCH) {
            let features = setup.features(chunk, setup.run.device)?;
            estimates.extend(Self::estimate(&critic, chunk, features).0);
        }
        Ok(BaselineVerdict {
            validation_mean_s: mean(&estimates),
            p_value: None,
            updated: None,
        })
    }
}
