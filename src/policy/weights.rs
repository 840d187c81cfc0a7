//! Trained models on disk: a folder with `policy.json` (the `PolicyConfig`) and `policy.bpk` (the
//! weights, burnpack). The shipped model, `models/twa/`, is embedded in the binary.

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device};

use super::model::{Policy, PolicyConfig};
use super::PolicyError;

pub const CONFIG_FILE: &str = "policy.json";
pub const WEIGHTS_FILE: &str = "policy.bpk";

const EMBEDDED_CONFIG: &str = include_str!("../../models/twa/policy.json");
const EMBEDDED_WEIGHTS: &[u8] = include_bytes!("../../models/twa/policy.bpk");

/// A policy with its configuration, ready for inference on `device`.
#[derive(Debug, Clone)]
pub struct TrainedPolicy {
    pub config: PolicyConfig,
    pub policy: Policy,
    pub device: Device,
}

impl TrainedPolicy {
    /// The model shipped in `models/twa/`.
    pub fn embedded(device: &Device) -> Result<Self, PolicyError> {
        let origin = Path::new("<embedded models/twa>");
        let config = parse_config(EMBEDDED_CONFIG, &origin.join(CONFIG_FILE))?;
        let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(EMBEDDED_WEIGHTS.to_vec()))
            .map_err(|e| model_file_error(&origin.join(WEIGHTS_FILE), e))?;
        Self::from_record(config, record, &origin.join(WEIGHTS_FILE), device)
    }

    /// A model folder written by `save` (or by `uav-aoi-planner train`).
    pub fn load(folder: &Path, device: &Device) -> Result<Self, PolicyError> {
        let config_path = folder.join(CONFIG_FILE);
        let text = std::fs::read_to_string(&config_path).map_err(|e| PolicyError::ModelFile {
            path: config_path.clone(),
            reason: format!("cannot read the model configuration: {e}"),
        })?;
        let config = parse_config(&text, &config_path)?;
        let weights_path = folder.join(WEIGHTS_FILE);
        if !weights_path.is_file() {
            return Err(PolicyError::ModelFile {
                path: weights_path,
                reason: "no such file: a model folder holds policy.json and policy.bpk".into(),
            });
        }
        let record =
            ModuleRecord::load(&weights_path).map_err(|e| model_file_error(&weights_path, e))?;
        Self::from_record(config, record, &weights_path, device)
    }

    /// A fresh (untrained) policy, its weights drawn with `seed`.
    pub fn initialised(config: PolicyConfig, device: &Device, seed: u64) -> Self {
        Self {
            policy: config.init_seeded(device, seed),
            config,
            device: device.clone(),
        }
    }

    fn from_record(
        config: PolicyConfig,
        record: ModuleRecord,
        origin: &Path,
        device: &Device,
    ) -> Result<Self, PolicyError> {
        let policy =
            config
                .init(device)
                .try_load_record(record)
                .map_err(|e| PolicyError::ModelFile {
                    path: origin.to_owned(),
                    reason: format!("the weights do not fit the configuration in policy.json: {e}"),
                })?;
        Ok(Self {
            config,
            policy,
            device: device.clone(),
        })
    }

    /// Writes `policy.json` and `policy.bpk` into `folder` (created if needed).
    pub fn save(&self, folder: &Path) -> Result<(), PolicyError> {
        save_policy(&self.config, self.policy.clone(), folder)
    }
}

/// Writes a model folder for `policy` (which may live on an autodiff device).
pub fn save_policy(
    config: &PolicyConfig,
    policy: Policy,
    folder: &Path,
) -> Result<(), PolicyError> {
    let write_error = |path: &Path, reason: String| PolicyError::ModelFile {
        path: path.to_owned(),
        reason,
    };
    std::fs::create_dir_all(folder).map_err(|e| write_error(folder, e.to_string()))?;
    let config_path = folder.join(CONFIG_FILE);
    let json = serde_json::to_string_pretty(config).expect("a config always serialises");
    std::fs::write(&config_path, json + "\n")
        .map_err(|e| write_error(&config_path, e.to_string()))?;
    let weights_path = folder.join(WEIGHTS_FILE);
    policy
        .save_file(&weights_path)
        .map_err(|e| write_error(&weights_path, e.to_string()))
}

fn parse_config(text: &str, origin: &Path) -> Result<PolicyConfig, PolicyError> {
    let deserializer = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(deserializer).map_err(|e| PolicyError::ModelFile {
        path: origin.to_owned(),
        reason: format!("not a transformer model configuration: {e}"),
    })
}

fn model_file_error(path: &Path, error: burn::store::RecordError) -> PolicyError {
    PolicyError::ModelFile {
        path: path.to_owned(),
        reason: format!("cannot read the weights: {error}"),
    }
}

#[cfg(test)]
mod tests {
    use super::super::features::FeatureBatch;
    use super::super::tests::{problems, tiny_config};
    use super::*;
    use crate::model::Problem;

    fn first_step_log_probs(model: &TrainedPolicy, problem: &Problem) -> Vec<f32> {
        let features = FeatureBatch::new(&model.config, &[problem], &model.device).unwrap();
        let encoded = model.policy.encode(features.clusters, features.start);
        let mut state = model.policy.start_decoding(&encoded);
        let clusters = problem.cluster_count();
        let log_probs = model
            .policy
            .step(&encoded, &mut state, &vec![false; clusters]);
        log_probs.into_data().try_to_vec().unwrap()
    }

    #[test]
    fn save_and_load_round_trip() {
        let device = Device::flex();
        let folder = tempfile::tempdir().unwrap();
        let model = TrainedPolicy::initialised(tiny_config(), &device, 0);
        model.save(folder.path()).unwrap();
        let loaded = TrainedPolicy::load(folder.path(), &device).unwrap();
        assert_eq!(loaded.config, model.config);
        let problem = &problems(6, 1, 2)[0];
        assert_eq!(
            first_step_log_probs(&loaded, problem),
            first_step_log_probs(&model, problem)
        );
    }

    #[test]
    fn missing_corrupt_and_mismatched_files_are_named() {
        let device = Device::flex();
        let folder = tempfile::tempdir().unwrap();
        let err = TrainedPolicy::load(&folder.path().join("nowhere"), &device).unwrap_err();
        assert!(err.to_string().contains("nowhere/policy.json"), "{err}");

        TrainedPolicy::initialised(tiny_config(), &device, 0)
            .save(folder.path())
            .unwrap();
        let weights = folder.path().join(WEIGHTS_FILE);
        let bytes = std::fs::read(&weights).unwrap();
        std::fs::write(&weights, &bytes[..bytes.len() / 3]).unwrap();
        let err = TrainedPolicy::load(folder.path(), &device)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("policy.bpk") && err.contains("cannot read"),
            "{err}"
        );

        std::fs::write(&weights, &bytes).unwrap();
        let wider = tiny_config().with_d_model(32);
        std::fs::write(
            folder.path().join(CONFIG_FILE),
            serde_json::to_string(&wider).unwrap(),
        )
        .unwrap();
        let err = TrainedPolicy::load(folder.path(), &device)
            .unwrap_err()
            .to_string();
        assert!(err.contains("do not fit the configuration"), "{err}");

        std::fs::write(folder.path().join(CONFIG_FILE), "{\"d_model\": \"wide\"}").unwrap();
        let err = TrainedPolicy::load(folder.path(), &device)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("policy.json") && err.contains("d_model"),
            "{err}"
        );
    }

    #[test]
    fn the_shipped_model_loads() {
        let model = TrainedPolicy::embedded(&Device::flex()).unwrap();
        assert_eq!(model.config.candidates_per_cluster, 25);
        let problem = &problems(10, 1, 1)[0];
        assert_eq!(first_step_log_probs(&model, problem).len(), 10);
    }
}
