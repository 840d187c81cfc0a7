//! The learned planners: a network chooses the visiting order, and the hover points are then
//! chosen by weighted A* (`hover_selection`). The paper's TWA* uses the transformer (`model`);
//! its baseline Ptr-A* uses the LSTM pointer network (`pointer`).
//!
//! `features` turns a `Problem` into the networks' input; `network` is what both networks offer
//! the rest; `decoding` turns a network into tours (greedy, sampling, beam search); `training`
//! is REINFORCE with a greedy-rollout baseline (transformer) or a `critic` (pointer network);
//! `weights` saves and loads trained models, including the ones shipped in the binary. The
//! backend is chosen at run time through the burn `Device` (`device`); `solver` is the learned
//! strategies' `Solver`, built by `build_learned`.

pub mod cpu;
pub mod critic;
pub mod decoding;
pub mod features;
pub mod model;
pub mod neighbourhood;
pub mod network;
pub mod pointer;
pub mod reconstruct;
pub mod solver;
pub mod training;
pub mod weights;

pub use model::{Policy, PolicyConfig};
pub use network::{NetworkConfig, TourNetwork};
pub use pointer::{PointerConfig, PointerNetwork, ReadingOrder, References};
pub(crate) use solver::build_learned;
pub use solver::{Decoding, LearnedSolver};
pub use weights::{Trained, TrainedPointer, TrainedPolicy};

use std::path::PathBuf;

use burn::tensor::Device;

use crate::params::PolicyDevice;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PolicyError {
    #[error("a batch needs at least one instance")]
    EmptyBatch,
    #[error("one batch mixes instances with {first} and {other} clusters")]
    MixedSizes { first: usize, other: usize },
    #[error(
        "the model reads {model} candidate hover points per cluster, but the parameters give \
         {problem} (grid_cells_per_side^2); retrain the model for this grid"
    )]
    CandidateCountMismatch { model: usize, problem: usize },
    #[error("{path}: {reason}")]
    ModelFile { path: PathBuf, reason: String },
    #[error("policy_device `gpu` needs a build with --features gpu")]
    NoGpu,
}

/// The burn device for `kind`: `cpu` is burn's `flex` backend; `gpu` is `wgpu` (only in builds
/// with the `gpu` feature).
pub fn device(kind: PolicyDevice) -> Result<Device, PolicyError> {
    match kind {
        PolicyDevice::Cpu => Ok(Device::flex()),
        #[cfg(feature = "gpu")]
        PolicyDevice::Gpu => Ok(Device::wgpu(burn::tensor::DeviceKind::default())),
        #[cfg(not(feature = "gpu"))]
        PolicyDevice::Gpu => Err(PolicyError::NoGpu),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::instance::InstanceDistribution;
    use crate::model::Problem;
    use crate::params::Params;

    /// A model small enough for tests to train in seconds.
    pub(crate) fn tiny_config() -> PolicyConfig {
        PolicyConfig::new()
            .with_d_model(16)
            .with_heads(2)
            .with_encoder_layers(1)
            .with_feed_forward(32)
    }

    /// A pointer network small enough for tests to train in seconds.
    pub(crate) fn tiny_pointer_config() -> PointerConfig {
        PointerConfig::new().with_hidden(16)
    }

    pub(crate) fn problems(clusters: usize, count: u64, first_seed: u64) -> Vec<Problem> {
        let params = Params::default();
        (first_seed..first_seed + count)
            .map(|seed| {
                let instance = InstanceDistribution::default().generate(clusters, seed);
                Problem::new(&instance, &params).unwrap()
            })
            .collect()
    }

    #[test]
    fn the_cpu_device_is_always_there() {
        assert!(device(PolicyDevice::Cpu).is_ok());
        #[cfg(not(feature = "gpu"))]
        assert!(device(PolicyDevice::Gpu)
            .unwrap_err()
            .to_string()
            .contains("--features gpu"));
    }
}
