//! Ptr-A*'s visiting-order network (Zhu et al., arXiv 2108.00354, after the pointer network of
//! Bello et al.): an LSTM encoder over the start and the clusters, an LSTM decoder fed the
//! embedding of the cluster visited last, and additive attention over one reference `e_j` per
//! cluster: one glimpse, then the pointer `C tanh(v . tanh(W_ref e_j + W_q g))`, visited clusters
//! masked in both.
//!
//! The encoder reads the clusters in their input order (an LSTM is not permutation invariant;
//! that is one of the differences to the transformer the paper's comparison measures), or by
//! angle (`ReadingOrder`). The decoder starts from the encoder's final state, with the start's
//! embedding as its first input. The references are Bello et al.'s encoder states or, in the
//! shipped model, the clusters' embeddings (`References`; with the encoder's states training
//! stalls, `docs/POINTER.md`); `W_ref e_j` is projected once per instance in `PointerEncoded`.

use burn::config::Config;
use burn::module::Module;
use burn::nn::{Linear, LinearConfig, Lstm, LstmConfig, LstmState};
use burn::tensor::activation::{log_softmax, softmax};
use burn::tensor::{Bool, Device, Tensor};

use super::features::{FeatureBatch, FeatureScales};
use super::network::{index_tensor, row_tokens, visited_mask, MASKED_SCORE};
use super::network::{Decoder, EmbeddedModel, EncodedRows, NetworkConfig, TourNetwork};

#[derive(Config, Debug, PartialEq)]
pub struct PointerConfig {
    /// Candidate hover points per cluster the model reads (3 numbers each); 25 with L_sub = 5.
    #[config(default = 25)]
    pub candidates_per_cluster: usize,
    /// Width of the embeddings, the LSTM states and the attention (128 in Bello et al.).
    #[config(default = 128)]
    pub hidden: usize,
    /// Attention glimpses before the pointer (1 in Bello et al.).
    #[config(default = 1)]
    pub glimpses: usize,
    /// C of the pointer `C tanh(u)`.
    #[config(default = 10.0)]
    pub tanh_clip: f64,
    /// Coordinates (m) are divided by this before they enter the model.
    #[config(default = 3000.0)]
    pub position_scale_m: f64,
    /// Node counts are divided by this before they enter the model.
    #[config(default = 30.0)]
    pub node_count_scale: f64,
    /// The order the encoder LSTM reads the clusters in (`None`: as given, Bello et al.'s).
    pub reading_order: Option<ReadingOrder>,
    /// What the glimpse and the pointer attend to (`None`: the encoder's states, Bello et al.'s).
    pub references: Option<References>,
}

/// The order the encoder reads the clusters in; the references keep the clusters' own order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum ReadingOrder {
    /// As the instance lists them (random for generated instances).
    Given,
    /// By the angle of the head around where the UAV is, counter-clockwise from east, so that
    /// neighbouring clusters are read one after the other.
    AngleAroundStart,
}

/// What the attention of the decoder reads for each cluster.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum References {
    /// The encoder LSTM's state after reading the cluster.
    EncoderStates,
    /// The cluster's own embedding (the encoder then only gives the decoder its first state).
    Embeddings,
    /// Their sum: the encoder's context with a residual path for the cluster's own features.
    EncoderStatesPlusEmbeddings,
}

impl NetworkConfig for PointerConfig {
    type Network = PointerNetwork;
    const KIND: &'static str = "pointer network";
    const EMBEDDED: EmbeddedModel = EmbeddedModel {
        folder: "models/ptr",
        config_json: include_str!("../../models/ptr/policy.json"),
        weights: include_bytes!("../../models/ptr/policy.bpk"),
    };

    fn feature_scales(&self) -> FeatureScales {
        FeatureScales {
            candidates_per_cluster: self.candidates_per_cluster,
            position_scale_m: self.position_scale_m,
            node_count_scale: self.node_count_scale,
            // The baseline of the paper reads only where the UAV is.
            packets_on_board_scale: None,
        }
    }

    fn init(&self, device: &Device) -> PointerNetwork {
        let h = self.hidden;
        let lstm = || LstmConfig::new(h, h, true).init(device);
        PointerNetwork {
            embedding: SequenceEmbedding::new(&self.feature_scales(), h, device),
            encoder: lstm(),
            decoder: lstm(),
            glimpse: AdditiveAttention::new(h, device),
            pointer: AdditiveAttention::new(h, device),
            glimpses: self.glimpses,
            tanh_clip: self.tanh_clip,
            reading_order: self.reading_order.unwrap_or(ReadingOrder::Given),
            references: self.references.unwrap_or(References::EncoderStates),
        }
    }
}

/// The start and the clusters embedded as one sequence, the start first.
#[derive(Module, Debug)]
pub(crate) struct SequenceEmbedding {
    cluster: Linear,
    start: Linear,
}

impl SequenceEmbedding {
    pub(crate) fn new(scales: &FeatureScales, hidden: usize, device: &Device) -> Self {
        Self {
            cluster: LinearConfig::new(scales.cluster_features(), hidden).init(device),
            start: LinearConfig::new(scales.start_features(), hidden).init(device),
        }
    }

    /// `[instances, clusters + 1, hidden]`.
    pub(crate) fn forward(&self, features: FeatureBatch) -> Tensor<3> {
        Tensor::cat(
            vec![
                self.start.forward(features.start),
                self.cluster.forward(features.clusters),
            ],
            1,
        )
    }
}

/// Bahdanau attention `v . tanh(W_ref e_j + W_q q)` with the references projected once.
#[derive(Module, Debug)]
pub(crate) struct AdditiveAttention {
    reference: Linear,
    query: Linear,
    score: Linear,
}

impl AdditiveAttention {
    pub(crate) fn new(hidden: usize, device: &Device) -> Self {
        let linear = |out| LinearConfig::new(hidden, out).with_bias(false).init(device);
        Self {
            reference: linear(hidden),
            query: linear(hidden),
            score: linear(1),
        }
    }

    /// `[instances, clusters, hidden]` projected references.
    pub(crate) fn project(&self, references: Tensor<3>) -> Tensor<3> {
        self.reference.forward(references)
    }

    /// Scores `[instances, group, clusters]` of `query` (`[instances, group, hidden]`) against
    /// the projected references of its instance.
    pub(crate) fn scores(&self, projected: &Tensor<3>, query: Tensor<3>) -> Tensor<3> {
        let [instances, group, hidden] = query.dims();
        let clusters = projected.dims()[1];
        let query = self
            .query
            .forward(query)
            .reshape([instances, group, 1, hidden]);
        let references = projected.clone().reshape([instances, 1, clusters, hidden]);
        self.score
            .forward((query + references).tanh())
            .reshape([instances, group, clusters])
    }

    /// The glimpse of `query`: the projected references weighted by the softmax of its scores,
    /// `[instances, group, hidden]`; `masked` (`[instances, group, clusters]`) references get
    /// weight 0.
    pub(crate) fn glimpse(
        &self,
        projected: &Tensor<3>,
        query: Tensor<3>,
        masked: Option<Tensor<3, Bool>>,
    ) -> Tensor<3> {
        let mut scores = self.scores(projected, query);
        if let Some(masked) = masked {
            scores = scores.mask_fill(masked, MASKED_SCORE);
        }
        softmax(scores, 2).matmul(projected.clone())
    }
}

#[derive(Module, Debug)]
pub struct PointerNetwork {
    embedding: SequenceEmbedding,
    encoder: Lstm,
    decoder: Lstm,
    glimpse: AdditiveAttention,
    pointer: AdditiveAttention,
    glimpses: usize,
    tanh_clip: f64,
    #[module(skip)]
    reading_order: ReadingOrder,
    #[module(skip)]
    references: References,
}

/// The encoder's output for a batch of instances, decoded `rows_per_instance` times each.
#[derive(Debug, Clone)]
pub struct PointerEncoded {
    /// `[instances, clusters + 1, hidden]`: the decoder's inputs, token 0 the start.
    embedded: Tensor<3>,
    /// `[instances, hidden]` each: the encoder's final state.
    final_state: LstmState<2>,
    /// `[instances, clusters, hidden]`: the clusters' references projected for the glimpse and
    /// for the pointer.
    glimpse_references: Tensor<3>,
    pointer_references: Tensor<3>,
    rows_per_instance: usize,
}

impl EncodedRows for PointerEncoded {
    fn instances(&self) -> usize {
        self.embedded.dims()[0]
    }

    fn clusters(&self) -> usize {
        self.embedded.dims()[1] - 1
    }

    fn rows_per_instance(&self) -> usize {
        self.rows_per_instance
    }

    fn with_rows_per_instance(&self, rows: usize) -> Self {
        Self {
            rows_per_instance: rows,
            ..self.clone()
        }
    }
}

/// Flat token indices (`instance * tokens + token`) that put each instance's tokens in reading
/// order, and those that put them back.
struct TokenPermutation {
    reading: Vec<usize>,
    back: Vec<usize>,
}

/// The start first, then the clusters by the angle of their head around the start.
fn angle_reading_order(features: &FeatureBatch) -> TokenPermutation {
    let [instances, clusters, per_cluster] = features.clusters.dims();
    let start_features = features.start.dims()[2];
    let host = |tensor: &Tensor<3>| -> Vec<f32> {
        tensor
            .to_data()
            .try_to_vec()
            .expect("the features are f32 on every backend")
    };
    let (start, heads) = (host(&features.start), host(&features.clusters));
    // The head's (x, y, 0, N) close each cluster's features.
    let head_offset = per_cluster - 4;
    let tokens = clusters + 1;
    let mut reading = Vec::with_capacity(instances * tokens);
    let mut back = vec![0; instances * tokens];
    for instance in 0..instances {
        let (x0, y0) = (
            start[instance * start_features],
            start[instance * start_features + 1],
        );
        let angle = |cluster: usize| {
            let at = (instance * clusters + cluster) * per_cluster + head_offset;
            (heads[at + 1] - y0).atan2(heads[at] - x0)
        };
        let mut order: Vec<usize> = (0..clusters).collect();
        order.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)).then(a.cmp(&b)));
        let first = instance * tokens;
        reading.push(first);
        reading.extend(order.iter().map(|&cluster| first + cluster + 1));
        for position in 0..tokens {
            back[reading[first + position]] = first + position;
        }
    }
    TokenPermutation { reading, back }
}

/// `tokens` (`[instances, tokens, d]`) with token `flat[i]` of the flattened batch at place `i`.
fn select_tokens(tokens: &Tensor<3>, flat: &[usize]) -> Tensor<3> {
    let [instances, count, d] = tokens.dims();
    tokens
        .clone()
        .reshape([instances * count, d])
        .select(0, index_tensor(flat, &tokens.device()))
        .reshape([instances, count, d])
}

#[derive(Debug, Clone)]
pub struct PointerState {
    /// `[batch, hidden]` each.
    lstm: LstmState<2>,
    /// `[batch, 1, hidden]`: what the decoder reads next.
    next_input: Tensor<3>,
}

impl TourNetwork for PointerNetwork {
    fn encode(&self, features: FeatureBatch) -> PointerEncoded {
        let reading = match self.reading_order {
            ReadingOrder::Given => None,
            ReadingOrder::AngleAroundStart => Some(angle_reading_order(&features)),
        };
        let embedded = self.embedding.forward(features);
        let (states, final_state) = match &reading {
            None => self.encoder.forward(embedded.clone(), None),
            Some(order) => {
                let (read, final_state) = self
                    .encoder
                    .forward(select_tokens(&embedded, &order.reading), None);
                (select_tokens(&read, &order.back), final_state)
            }
        };
        let [instances, tokens, hidden] = states.dims();
        let references = match self.references {
            References::EncoderStates => states,
            References::Embeddings => embedded.clone(),
            References::EncoderStatesPlusEmbeddings => states + embedded.clone(),
        }
        .slice([0..instances, 1..tokens, 0..hidden]);
        PointerEncoded {
            glimpse_references: self.glimpse.project(references.clone()),
            pointer_references: self.pointer.project(references),
            embedded,
            final_state,
            rows_per_instance: 1,
        }
    }
}

impl Decoder for PointerNetwork {
    type Encoded = PointerEncoded;
    type State = PointerState;
    type LogProbs = Tensor<2>;

    fn start_decoding(&self, encoded: &PointerEncoded) -> PointerState {
        let instance_of_row: Vec<usize> = (0..encoded.batch())
            .map(|row| row / encoded.rows_per_instance)
            .collect();
        let rows = index_tensor(&instance_of_row, &encoded.embedded.device());
        PointerState {
            lstm: LstmState::new(
                encoded.final_state.cell.clone().select(0, rows.clone()),
                encoded.final_state.hidden.clone().select(0, rows),
            ),
            next_input: row_tokens(&encoded.embedded, encoded.rows_per_instance, |_| 0),
        }
    }

    fn step(
        &self,
        encoded: &PointerEncoded,
        state: &mut PointerState,
        visited: &[bool],
    ) -> Tensor<2> {
        let (batch, group) = (encoded.batch(), encoded.rows_per_instance);
        let (instances, clusters) = (encoded.instances(), encoded.clusters());
        let device = encoded.embedded.device();
        let visited = visited_mask(visited, batch, clusters, &device);
        let grouped_mask: Tensor<3, Bool> = visited.clone().reshape([instances, group, clusters]);

        let (_, lstm) = self
            .decoder
            .forward(state.next_input.clone(), Some(state.lstm.clone()));
        let hidden = lstm.hidden.dims()[1];
        let mut query = lstm.hidden.clone().reshape([instances, group, hidden]);
        state.lstm = lstm;
        for _ in 0..self.glimpses {
            query = self.glimpse.glimpse(
                &encoded.glimpse_references,
                query,
                Some(grouped_mask.clone()),
            );
        }
        let scores = self
            .pointer
            .scores(&encoded.pointer_references, query)
            .reshape([batch, clusters])
            .tanh()
            .mul_scalar(self.tanh_clip)
            .mask_fill(visited, MASKED_SCORE);
        log_softmax(scores, 1)
    }

    fn advance(&self, encoded: &PointerEncoded, state: &mut PointerState, chosen: &[usize]) {
        state.next_input = row_tokens(&encoded.embedded, encoded.rows_per_instance, |row| {
            chosen[row] + 1
        });
    }

    fn reorder(state: PointerState, rows: &[usize]) -> PointerState {
        let rows = index_tensor(rows, &state.next_input.device());
        PointerState {
            lstm: LstmState::new(
                state.lstm.cell.select(0, rows.clone()),
                state.lstm.hidden.select(0, rows.clone()),
            ),
            next_input: state.next_input.select(0, rows),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instance::InstanceDistribution;
    use crate::model::Problem;
    use crate::params::Params;
    use crate::policy::network::NetworkConfig;
    use crate::policy::tests::tiny_pointer_config;

    /// The first step's log probabilities of one instance, in the clusters' order.
    fn first_step(config: &PointerConfig, network: &PointerNetwork, problem: &Problem) -> Vec<f32> {
        let features = FeatureBatch::new(&config.feature_scales(), &[problem], &Device::flex())
            .expect("the features fit the model");
        let encoded = network.encode(features);
        let mut state = network.start_decoding(&encoded);
        let visited = vec![false; problem.cluster_count()];
        network
            .step(&encoded, &mut state, &visited)
            .to_data()
            .try_to_vec()
            .expect("f32")
    }

    /// Largest difference between the log probabilities of the instance and of the same instance
    /// with its clusters listed in reverse.
    fn change_when_listed_in_reverse(config: PointerConfig) -> f32 {
        let network = config.init_seeded(&Device::flex(), 3);
        let params = Params::default();
        let mut instance = InstanceDistribution::default().generate(8, 11);
        let given = Problem::new(&instance, &params).expect("a valid instance");
        instance.clusters.reverse();
        let reversed = Problem::new(&instance, &params).expect("a valid instance");
        let (given, mut reversed) = (
            first_step(&config, &network, &given),
            first_step(&config, &network, &reversed),
        );
        reversed.reverse();
        given
            .iter()
            .zip(&reversed)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max)
    }

    #[test]
    fn reading_by_angle_makes_the_listed_order_irrelevant() {
        let by_angle =
            tiny_pointer_config().with_reading_order(Some(ReadingOrder::AngleAroundStart));
        assert!(change_when_listed_in_reverse(by_angle) < 1e-5);
        // Bello et al.'s encoder reads the clusters as listed, and its states show it.
        assert!(change_when_listed_in_reverse(tiny_pointer_config()) > 1e-4);
    }
}
