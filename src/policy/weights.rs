//! Trained models on disk: a folder with `policy.json` (the network's configuration) and
//! `policy.bpk` (the weights, burnpack). The shipped models, `models/twa/` (transformer) and
//! `models/ptr/` (pointer network), are embedded in the binary.

use std::path::Path;

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device};

use super::features::FeatureBatch;
use super::model::PolicyConfig;
use super::network::{Decoder, EmbeddedModel, Inference, NetworkConfig, TourNetwork};
use super::pointer::PointerConfig;
use super::PolicyError;
use crate::model::Problem;

pub(crate) const CONFIG_FILE: &str = "policy.json";
const WEIGHTS_FILE: &str = "policy.bpk";

/// A network with the configuration it was built from, on the device it runs on.
#[derive(Debug, Clone)]
pub struct Trained<C: NetworkConfig> {
    pub config: C,
    pub network: C::Network,
    pub device: Device,
}

impl<C: NetworkConfig> Inference for Trained<C> {
    type Decoder = C::Network;

    fn decoder(&self) -> &C::Network {
        &self.network
    }

    fn encode(
        &self,
        problems: &[&Problem],
    ) -> Result<<C::Network as Decoder>::Encoded, PolicyError> {
        let features = FeatureBatch::new(&self.config.feature_scales(), problems, &self.device)?;
        Ok(self.network.encode(features))
    }
}

pub type TrainedPolicy = Trained<PolicyConfig>;
pub type TrainedPointer = Trained<PointerConfig>;

impl<C: NetworkConfig> Trained<C> {
    /// The model compiled into the binary.
    #[cfg(test)]
    pub(crate) fn embedded(device: &Device) -> Result<Self, PolicyError> {
        Self::from_embedded(&C::EMBEDDED, device)
    }

    /// `shipped`, one of the models compiled into the binary.
    pub(crate) fn from_embedded(
        shipped: &EmbeddedModel,
        device: &Device,
    ) -> Result<Self, PolicyError> {
        let origin = std::path::PathBuf::from(format!("<embedded {}>", shipped.folder));
        let config = parse_config::<C>(shipped.config_json, &origin.join(CONFIG_FILE))?;
        let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(shipped.weights.to_vec()))
            .map_err(|e| model_file_error(&origin.join(WEIGHTS_FILE), e))?;
        Self::from_record(config, record, &origin.join(WEIGHTS_FILE), device)
    }

    /// A model folder written by `save` (or by `train`).
    pub fn load(folder: &Path, device: &Device) -> Result<Self, PolicyError> {
        let config_path = folder.join(CONFIG_FILE);
        let text = std::fs::read_to_string(&config_path).map_err(|e| PolicyError::ModelFile {
            path: config_path.clone(),
            reason: format!("cannot read the model configuration: {e}"),
        })?;
        let config = parse_config::<C>(&text, &config_path)?;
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

    /// The model in `folder` as a network configured by `config`, whose weights must fit
    /// (`NetworkConfig::same_weights_as`): a run resumed with another decoding.
    pub(crate) fn load_as(folder: &Path, config: &C, device: &Device) -> Result<Self, PolicyError> {
        let saved = Self::load(folder, device)?;
        if !config.same_weights_as(&saved.config) {
            return Err(PolicyError::ModelFile {
                path: folder.join(CONFIG_FILE),
                reason: "its weights do not fit the run's policy configuration".into(),
            });
        }
        let network = config.init(device).load_record(saved.network.into_record());
        Ok(Self {
            config: config.clone(),
            network,
            device: device.clone(),
        })
    }

    /// An untrained model with seeded weights.
    #[cfg(test)]
    pub(crate) fn initialised(config: C, device: &Device, seed: u64) -> Self {
        Self {
            network: config.init_seeded(device, seed),
            config,
            device: device.clone(),
        }
    }

    fn from_record(
        config: C,
        record: ModuleRecord,
        origin: &Path,
        device: &Device,
    ) -> Result<Self, PolicyError> {
        let network =
            config
                .init(device)
                .try_load_record(record)
                .map_err(|e| PolicyError::ModelFile {
                    path: origin.to_owned(),
                    reason: format!("the weights do not fit the configuration in policy.json: {e}"),
                })?;
        Ok(Self {
            config,
            network,
            device: device.clone(),
        })
    }

    #[cfg(test)]
    pub(crate) fn save(&self, folder: &Path) -> Result<(), PolicyError> {
        save_network(&self.config, self.network.clone(), folder)
    }
}

/// Writes `network` and its `config` as a model folder.
pub(crate) fn save_network<C: NetworkConfig>(
    config: &C,
    network: C::Network,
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
    network
        .save_file(&weights_path)
        .map_err(|e| write_error(&weights_path, e.to_string()))
}

fn parse_config<C: NetworkConfig>(text: &str, origin: &Path) -> Result<C, PolicyError> {
    let deserializer = &mut serde_json::Deserializer::from_str(text);
    let config: C =
        serde_path_to_error::deserialize(deserializer).map_err(|e| PolicyError::ModelFile {
            path: origin.to_owned(),
            reason: format!("not a {} model configuration: {e}", C::KIND),
        })?;
    match config.problem() {
        Some(problem) => Err(PolicyError::ModelFile {
            path: origin.to_owned(),
            reason: problem.to_owned(),
        }),
        None => Ok(config),
    }
}

fn model_file_error(path: &Path, error: burn::store::RecordError) -> PolicyError {
    PolicyError::ModelFile {
        path: path.to_owned(),
        reason: format!("cannot read the weights: {error}"),
    }
}

#[cfg(test)]
mod tests {
    use super::super::network::Decoder;
    use super::super::tests::{problems, tiny_config, tiny_pointer_config};
    use super::*;
    use crate::model::Problem;

    fn first_step_log_probs<C: NetworkConfig>(model: &Trained<C>, problem: &Problem) -> Vec<f32> {
        let encoded = model.encode(&[problem]).unwrap();
        let mut state = model.network.start_decoding(&encoded);
        let clusters = problem.cluster_count();
        let log_probs = model
            .network
            .step(&encoded, &mut state, &vec![false; clusters]);
        log_probs.into_data().try_to_vec().unwrap()
    }

    fn round_trip<C: NetworkConfig>(config: C) {
        let device = Device::flex();
        let folder = tempfile::tempdir().unwrap();
        let model = Trained::initialised(config, &device, 0);
        model.save(folder.path()).unwrap();
        let loaded = Trained::<C>::load(folder.path(), &device).unwrap();
        assert_eq!(loaded.config, model.config);
        let problem = &problems(6, 1, 2)[0];
        assert_eq!(
            first_step_log_probs(&loaded, problem),
            first_step_log_probs(&model, problem)
        );
    }

    #[test]
    fn save_and_load_round_trip() {
        round_trip(tiny_config());
        round_trip(tiny_pointer_config());
    }

    #[test]
    fn one_kind_of_model_is_not_read_as_the_other() {
        let device = Device::flex();
        let folder = tempfile::tempdir().unwrap();
        TrainedPolicy::initialised(tiny_config(), &device, 0)
            .save(folder.path())
            .unwrap();
        let err = TrainedPointer::load(folder.path(), &device)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("not a pointer network model configuration")
                && err.contains("missing field `hidden`"),
            "{err}"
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
        let err = TrainedPolicy::load_as(folder.path(), &tiny_config(), &device).unwrap_err();
        assert!(
            err.to_string().contains("do not fit the configuration"),
            "{err}"
        );

        // Another decoding fits the same weights; a neighbourhood of none does not decode.
        let local = tiny_config().with_neighbourhood(Some(3));
        std::fs::write(
            folder.path().join(CONFIG_FILE),
            serde_json::to_string(&tiny_config()).unwrap(),
        )
        .unwrap();
        let loaded = TrainedPolicy::load_as(folder.path(), &local, &device).unwrap();
        assert_eq!(loaded.config, local);
        std::fs::write(
            folder.path().join(CONFIG_FILE),
            serde_json::to_string(&tiny_config().with_neighbourhood(Some(0))).unwrap(),
        )
        .unwrap();
        let err = TrainedPolicy::load(folder.path(), &device)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`policy.neighbourhood`"), "{err}");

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
    fn the_shipped_models_load() {
        let problem = &problems(10, 1, 1)[0];
        let transformer = TrainedPolicy::embedded(&Device::flex()).unwrap();
        assert_eq!(transformer.config.candidates_per_cluster, 25);
        assert_eq!(first_step_log_probs(&transformer, problem).len(), 10);
        let pointer = TrainedPointer::embedded(&Device::flex()).unwrap();
        assert_eq!(pointer.config.candidates_per_cluster, 25);
        assert_eq!(first_step_log_probs(&pointer, problem).len(), 10);
    }
}
