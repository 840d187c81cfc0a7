//! The critic of Ptr-A*'s actor-critic training: a network that estimates the total AoI of the
//! tour the policy samples for an instance, the REINFORCE baseline of `training`.
//!
//! It reads the same features as the policy: an LSTM encoder over the start and the clusters, one
//! attention glimpse with the final state as query, and two dense layers (Bello et al.'s critic).
//! It predicts `ln(AoI / reference)`, where the reference is the total AoI of the nearest-neighbour
//! order with optimal hover points: a scale-free target, so one critic serves every instance size
//! and an untrained critic (output 0) is already a sensible baseline.

use burn::module::Module;
use burn::nn::{Linear, LinearConfig, Lstm, LstmConfig};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor};

use super::features::FeatureBatch;
use super::network::{reseeded, NetworkConfig};
use super::pointer::{AdditiveAttention, PointerConfig, SequenceEmbedding};
use crate::hover_selection::select_layered_dp;
use crate::model::Problem;
use crate::solvers::nearest_neighbour_order;

#[derive(Module, Debug)]
pub struct Critic {
    embedding: SequenceEmbedding,
    encoder: Lstm,
    glimpse: AdditiveAttention,
    dense: Linear,
    output: Linear,
}

impl Critic {
    /// A critic as wide as the policy `config` describes, weights drawn from `seed`.
    pub fn new(config: &PointerConfig, device: &Device, seed: u64) -> Self {
        let h = config.hidden;
        let critic = Critic {
            embedding: SequenceEmbedding::new(&config.feature_scales(), h, device),
            encoder: LstmConfig::new(h, h, true).init(device),
            glimpse: AdditiveAttention::new(h, device),
            dense: LinearConfig::new(h, h).init(device),
            output: LinearConfig::new(h, 1).init(device),
        };
        reseeded(critic, seed)
    }

    /// `[instances]`: the predicted `ln(AoI / reference)` of each instance.
    pub fn forward(&self, features: FeatureBatch) -> Tensor<1> {
        let embedded = self.embedding.forward(features);
        let (states, final_state) = self.encoder.forward(embedded, None);
        let [instances, tokens, hidden] = states.dims();
        let references = self
            .glimpse
            .project(states.slice([0..instances, 1..tokens, 0..hidden]));
        let query = final_state.hidden.reshape([instances, 1, hidden]);
        let glimpse = self
            .glimpse
            .glimpse(&references, query, None)
            .reshape([instances, hidden]);
        self.output
            .forward(relu(self.dense.forward(glimpse)))
            .reshape([instances])
    }
}

/// The total AoI (s) the critic's predictions are relative to.
pub(crate) fn reference_aoi_s(problem: &Problem) -> f64 {
    select_layered_dp(problem, &nearest_neighbour_order(problem)).total_aoi_s
}
