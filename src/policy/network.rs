//! What decoding, training, saving and the solvers need of a visiting-order network, so the
//! transformer (`model`, TWA*) and the LSTM pointer network (`pointer`, Ptr-A*) share them.
//!
//! A network encodes a batch of instances once (`encode`) and then decodes one cluster per step
//! for every row (tour) of the batch: `step` gives the log probabilities of the next cluster,
//! `advance` feeds back the clusters chosen, `reorder` lets beam search continue other rows.

use std::borrow::Cow;

use burn::config::Config;
use burn::module::{Module, ModuleMapper, Param};
use burn::tensor::{Bool, Device, Int, Tensor, TensorData};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::features::{FeatureBatch, FeatureScales};
use super::PolicyError;
use crate::model::Problem;

/// The configuration of a network kind: it builds the network and names its shipped model.
pub trait NetworkConfig:
    Config + Clone + PartialEq + std::fmt::Debug + Send + Sync + 'static
{
    type Network: TourNetwork;
    /// How error messages name the kind ("transformer", "pointer network").
    const KIND: &'static str;
    /// The model compiled into the binary.
    const EMBEDDED: EmbeddedModel;

    fn feature_scales(&self) -> FeatureScales;

    /// Whether `other`'s weights fit this configuration (`Trained::load_as`): the two differ at
    /// most in how they decode.
    fn same_weights_as(&self, other: &Self) -> bool {
        self == other
    }

    /// What is wrong with this configuration, if anything (checked for model files and
    /// training runs).
    fn problem(&self) -> Option<&'static str> {
        None
    }

    /// A network with burn's default initialisation (overwritten when weights are loaded).
    fn init(&self, device: &Device) -> Self::Network;

    /// A fresh network whose weights are drawn from ChaCha8 seeded by `seed`: uniform in
    /// +-1/sqrt(fan_in) for matrices, zero biases, unit layer norms. (burn's own generator is one
    /// global state shared by all threads, so its draws depend on what else runs.)
    fn init_seeded(&self, device: &Device, seed: u64) -> Self::Network {
        reseeded(self.init(device), seed)
    }
}

/// `module` with every weight redrawn from ChaCha8 seeded by `seed` (see `init_seeded`).
pub(crate) fn reseeded<M: Module>(module: M, seed: u64) -> M {
    module.map(&mut SeededInit {
        rng: ChaCha8Rng::seed_from_u64(seed),
        path: Vec::new(),
    })
}

/// A model folder's two files, compiled in with `include_str!` / `include_bytes!`.
#[derive(Clone, Copy)]
pub struct EmbeddedModel {
    /// The repository folder they come from, for messages.
    pub folder: &'static str,
    pub config_json: &'static str,
    pub weights: &'static [u8],
}

/// What decoding (`decoding`: greedy, sampling, beam search) needs of a network: the burn
/// networks (`TourNetwork`) and the transformer's CPU form (`cpu::CpuPolicy`). A network decodes
/// one cluster per step for every row (tour) of an encoded batch.
pub trait Decoder: Sync {
    type Encoded: EncodedRows;
    type State;
    /// `[batch, clusters]` log probabilities, row-major.
    type LogProbs: HostLogProbs;

    fn start_decoding(&self, encoded: &Self::Encoded) -> Self::State;

    /// One decoding step: the log probabilities of the next cluster. `visited` (row-major
    /// `[batch, clusters]`) is true for clusters already in the tour; they get probability 0,
    /// and at least one per row must be false.
    fn step(
        &self,
        encoded: &Self::Encoded,
        state: &mut Self::State,
        visited: &[bool],
    ) -> Self::LogProbs;

    /// Feeds back the cluster chosen for each row (`chosen[row]`).
    fn advance(&self, encoded: &Self::Encoded, state: &mut Self::State, chosen: &[usize]);

    /// Row `i` of the result continues row `rows[i]` of `state` (beam search).
    fn reorder(state: Self::State, rows: &[usize]) -> Self::State;
}

/// A burn network: trainable (its log probabilities are tensors that carry gradients), saved
/// and loaded as a burn `Module`.
pub trait TourNetwork: Module + Decoder<LogProbs = Tensor<2>> + 'static {
    fn encode(&self, features: FeatureBatch) -> Self::Encoded;
}

/// A network ready to plan: it encodes problems for its `Decoder`. A trained burn network
/// (`weights::Trained`) is one, and so is the transformer's CPU form (`cpu::CpuPolicy`).
pub trait Inference: Send + Sync {
    type Decoder: Decoder;

    fn decoder(&self) -> &Self::Decoder;

    /// Problems with the same number of clusters, encoded together.
    fn encode(
        &self,
        problems: &[&Problem],
    ) -> Result<<Self::Decoder as Decoder>::Encoded, PolicyError>;
}

/// A step's log probabilities as host values, for the choice of each row.
pub trait HostLogProbs {
    fn host(&self) -> Cow<'_, [f32]>;
}

impl HostLogProbs for Tensor<2> {
    fn host(&self) -> Cow<'_, [f32]> {
        let data: TensorData = self.to_data();
        Cow::Owned(
            data.try_to_vec::<f32>()
                .expect("the policy computes in f32 on every backend"),
        )
    }
}

impl HostLogProbs for Vec<f32> {
    fn host(&self) -> Cow<'_, [f32]> {
        Cow::Borrowed(self)
    }
}

/// An encoded batch of instances with the same number of clusters, decoded `rows_per_instance`
/// times each, instance-major: row `r` decodes instance `r / rows_per_instance`.
pub trait EncodedRows: Clone + Send + Sync {
    fn instances(&self) -> usize;
    fn clusters(&self) -> usize;
    fn rows_per_instance(&self) -> usize;
    /// The same encoding decoded `rows` times per instance (rollouts, samples, beams).
    fn with_rows_per_instance(&self, rows: usize) -> Self;

    /// Decoder rows: instances x rows per instance.
    fn batch(&self) -> usize {
        self.instances() * self.rows_per_instance()
    }
}

/// `[rows, 1, d]`: for each decoder row (`rows_per_instance` per instance of `tokens`,
/// `[instances, tokens, d]`), token `token_of(row)` of its instance.
pub(crate) fn row_tokens(
    tokens: &Tensor<3>,
    rows_per_instance: usize,
    token_of: impl Fn(usize) -> usize,
) -> Tensor<3> {
    let [instances, token_count, d] = tokens.dims();
    let batch = instances * rows_per_instance;
    let flat: Vec<usize> = (0..batch)
        .map(|row| (row / rows_per_instance) * token_count + token_of(row))
        .collect();
    tokens
        .clone()
        .reshape([instances * token_count, d])
        .select(0, index_tensor(&flat, &tokens.device()))
        .reshape([batch, 1, d])
}

struct SeededInit {
    rng: ChaCha8Rng,
    path: Vec<String>,
}

impl ModuleMapper for SeededInit {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_owned());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let shape = param.lazy_shape();
        let values: Vec<f32> = match (shape.as_slice(), self.path.last().map(String::as_str)) {
            (&[fan_in, _], _) => {
                let bound = 1.0 / (fan_in as f32).sqrt();
                (0..shape.num_elements())
                    .map(|_| self.rng.gen_range(-bound..bound))
                    .collect()
            }
            (_, Some("gamma")) => vec![1.0; shape.num_elements()],
            _ => vec![0.0; shape.num_elements()],
        };
        let tensor = Tensor::from_data(TensorData::new(values, shape), &param.lazy_device());
        let id = param.id;
        param.transform_for_load(tensor, id)
    }
}

/// Added to masked attention scores; `exp` of it underflows to 0 in f32.
pub(crate) const MASKED_SCORE: f64 = -1.0e4;

/// `[batch, clusters]`, true where a row has visited a cluster.
pub(crate) fn visited_mask(
    visited: &[bool],
    batch: usize,
    clusters: usize,
    device: &Device,
) -> Tensor<2, Bool> {
    Tensor::from_data(TensorData::new(visited.to_vec(), [batch, clusters]), device)
}

pub(crate) fn index_tensor(indices: &[usize], device: &Device) -> Tensor<1, Int> {
    let values: Vec<i64> = indices.iter().map(|&i| i as i64).collect();
    Tensor::from_data(TensorData::new(values, [indices.len()]), device)
}
