//! The model's input (spec "The transformer"): per cluster the 25 candidates' (x, y, z), the head
//! (x, y, 0) and N_m, 79 numbers; for the start token where the UAV is, (x, y, 0): the base `c0`
//! before take-off, the UAV's position `u` in flight. A model conditioned on the mission's state
//! (`state_conditioned`) also reads, in the start token, the landing point (x, y) and the packets
//! on board `B` (`docs/POLICY.md`, *Missions in progress*). Every number is scaled by a fixed
//! constant of the model's config, never per instance, so one model reads instances of any size
//! and extent alike.

use burn::tensor::{Device, Tensor, TensorData};

use super::PolicyError;
use crate::model::Problem;

/// Numbers per start token: (x, y, z) of where the UAV is.
const UNCONDITIONED_START_FEATURES: usize = 3;
/// ... and, conditioned on the state, the landing point's (x, y) and B.
const CONDITIONED_START_FEATURES: usize = 6;

/// What a network's configuration fixes about its input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureScales {
    /// Candidate hover points per cluster the model reads (3 numbers each); 25 with L_sub = 5.
    pub candidates_per_cluster: usize,
    /// Coordinates (m) are divided by this before they enter the model.
    pub position_scale_m: f64,
    /// Node counts are divided by this before they enter the model.
    pub node_count_scale: f64,
    /// `Some(scale)`: the start token also carries the landing point and the packets on board
    /// divided by `scale`.
    pub packets_on_board_scale: Option<f64>,
}

impl FeatureScales {
    /// Numbers per start token.
    pub(crate) fn start_features(&self) -> usize {
        match self.packets_on_board_scale {
            Some(_) => CONDITIONED_START_FEATURES,
            None => UNCONDITIONED_START_FEATURES,
        }
    }

    /// Numbers per cluster token: the candidates' (x, y, z), the head (x, y, 0) and N_m.
    pub(crate) fn cluster_features(&self) -> usize {
        3 * self.candidates_per_cluster + 4
    }
}

/// The model's input for a batch of problems with the same number of clusters, as host values.
#[derive(Debug, Clone)]
pub struct HostFeatures {
    pub instances: usize,
    pub clusters: usize,
    /// Row-major `[instances, clusters, cluster_features]`.
    pub cluster_values: Vec<f32>,
    /// Row-major `[instances, start_features]`.
    pub start_values: Vec<f32>,
    pub cluster_features: usize,
    pub start_features: usize,
}

impl HostFeatures {
    pub fn new(config: &FeatureScales, problems: &[&Problem]) -> Result<Self, PolicyError> {
        let first = problems.first().ok_or(PolicyError::EmptyBatch)?;
        let clusters = first.cluster_count();
        let cluster_features = config.cluster_features();
        let mut cluster_values = Vec::with_capacity(problems.len() * clusters * cluster_features);
        let start_features = config.start_features();
        let mut start_values = Vec::with_capacity(problems.len() * start_features);
        for problem in problems {
            check_fits(config, problem, clusters)?;
            push_cluster_features(config, problem, &mut cluster_values);
            let scale = config.position_scale_m;
            start_values.extend([
                (problem.departure_in_map.x / scale) as f32,
                (problem.departure_in_map.y / scale) as f32,
                0.0,
            ]);
            if let Some(packets_scale) = config.packets_on_board_scale {
                start_values.extend([
                    (problem.start_in_map.x / scale) as f32,
                    (problem.start_in_map.y / scale) as f32,
                    (problem.packets_on_board / packets_scale) as f32,
                ]);
            }
        }
        Ok(Self {
            instances: problems.len(),
            clusters,
            cluster_values,
            start_values,
            cluster_features,
            start_features,
        })
    }
}

impl HostFeatures {
    /// The scaled (x, y) of instance `instance`'s tokens: where the UAV is (token 0), then
    /// each cluster's head.
    pub(crate) fn token_positions(&self, instance: usize) -> Vec<(f32, f32)> {
        let start = &self.start_values[instance * self.start_features..][..2];
        let clusters = &self.cluster_values[instance * self.clusters * self.cluster_features..]
            [..self.clusters * self.cluster_features];
        // The head's (x, y) follow the candidates' 3 numbers each (`push_cluster_features`).
        let head = self.cluster_features - 4;
        std::iter::once((start[0], start[1]))
            .chain(
                clusters
                    .chunks_exact(self.cluster_features)
                    .map(|values| (values[head], values[head + 1])),
            )
            .collect()
    }
}

/// The model's input for a batch of problems with the same number of clusters, as tensors.
#[derive(Debug, Clone)]
pub struct FeatureBatch {
    /// `[batch, clusters, cluster_features]`.
    pub clusters: Tensor<3>,
    /// `[batch, 1, start_features]`.
    pub start: Tensor<3>,
    /// Per instance, `HostFeatures::token_positions` (for local decoding's neighbourhoods).
    pub token_positions: Vec<Vec<(f32, f32)>>,
}

impl FeatureBatch {
    pub fn new(
        config: &FeatureScales,
        problems: &[&Problem],
        device: &Device,
    ) -> Result<Self, PolicyError> {
        let host = HostFeatures::new(config, problems)?;
        let batch = host.instances;
        let token_positions = (0..batch).map(|i| host.token_positions(i)).collect();
        Ok(Self {
            token_positions,
            clusters: Tensor::from_data(
                TensorData::new(
                    host.cluster_values,
                    [batch, host.clusters, host.cluster_features],
                ),
                device,
            ),
            start: Tensor::from_data(
                TensorData::new(host.start_values, [batch, 1, host.start_features]),
                device,
            ),
        })
    }
}

fn check_fits(
    config: &FeatureScales,
    problem: &Problem,
    clusters: usize,
) -> Result<(), PolicyError> {
    if problem.candidates_per_cluster != config.candidates_per_cluster {
        return Err(PolicyError::CandidateCountMismatch {
            model: config.candidates_per_cluster,
            problem: problem.candidates_per_cluster,
        });
    }
    if problem.cluster_count() != clusters {
        return Err(PolicyError::MixedSizes {
            first: clusters,
            other: problem.cluster_count(),
        });
    }
    Ok(())
}

fn push_cluster_features(config: &FeatureScales, problem: &Problem, out: &mut Vec<f32>) {
    let scale = config.position_scale_m;
    let per_cluster = problem.candidates_per_cluster;
    for (cluster, site) in problem.clusters.iter().enumerate() {
        for candidate in cluster * per_cluster..(cluster + 1) * per_cluster {
            out.extend([
                (problem.candidate_x_m[candidate] / scale) as f32,
                (problem.candidate_y_m[candidate] / scale) as f32,
                (problem.height_m / scale) as f32,
            ]);
        }
        out.extend([
            (site.head_in_map.x / scale) as f32,
            (site.head_in_map.y / scale) as f32,
            0.0,
            (f64::from(site.node_count) / config.node_count_scale) as f32,
        ]);
    }
}
