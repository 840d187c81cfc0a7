use super::super::tests::{tiny_config, tiny_pointer_config};
use super::super::weights::{TrainedPointer, TrainedPolicy};
use super::*;

fn quick_config(policy: Architecture, epochs: usize) -> TrainingConfig {
    TrainingConfig::new(policy, vec![6])
        .with_epochs(epochs)
        .with_steps_per_epoch(8)
        .with_batch_instances(16)
        .with_rollouts_per_instance(4)
        .with_learning_rate(2e-3)
        .with_validation_instances(48)
        .with_validation_clusters(6)
        .with_seed(3)
}

fn architectures() -> [Architecture; 3] {
    [
        Architecture::Transformer(tiny_config()),
        Architecture::Pointer(tiny_pointer_config()),
        Architecture::PointerRollout(tiny_pointer_config()),
    ]
}

fn train_in(
    folder: &Path,
    config: &TrainingConfig,
    resume: bool,
) -> Result<Vec<EpochReport>, TrainingError> {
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
    train(config, &run)
}

/// The greedy validation mean of the policy a run of `config` starts from.
fn untrained_validation_mean(config: &TrainingConfig) -> f64 {
    fn greedy_mean<C: NetworkConfig>(network: &C, config: &TrainingConfig) -> f64 {
        let validation = validation_problems(config, &Params::default()).unwrap();
        let refs: Vec<&Problem> = validation.iter().collect();
        let untrained = network.init_seeded(&Device::flex(), config.seed);
        mean(&greedy_costs(network, &untrained, &refs, &Device::flex()).unwrap())
    }
    match &config.policy {
        Architecture::Transformer(network) => greedy_mean(network, config),
        Architecture::Pointer(network) | Architecture::PointerRollout(network) => {
            greedy_mean(network, config)
        }
    }
}

#[test]
fn a_short_run_lowers_the_validation_aoi() {
    for architecture in architectures() {
        let folder = tempfile::tempdir().unwrap();
        let config = quick_config(architecture.clone(), 4);
        let reports = train_in(folder.path(), &config, false).unwrap();
        let untrained = untrained_validation_mean(&config);
        let best = reports
            .iter()
            .map(|r| r.validation_mean_s)
            .fold(f64::INFINITY, f64::min);
        assert!(
            best < 0.97 * untrained,
            "{architecture}: {untrained} -> {best}"
        );
        assert!(reports
            .iter()
            .all(|r| r.validation_gap_percent.unwrap() >= -1e-9));
        let csv = std::fs::read_to_string(folder.path().join("validation.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + 4);
        let saved = folder.path().join("model");
        match architecture {
            Architecture::Transformer(network) => {
                assert_eq!(
                    TrainedPolicy::load(&saved, &Device::flex()).unwrap().config,
                    network
                )
            }
            Architecture::Pointer(network) | Architecture::PointerRollout(network) => {
                assert_eq!(
                    TrainedPointer::load(&saved, &Device::flex())
                        .unwrap()
                        .config,
                    network
                )
            }
        }
    }
}

#[test]
fn a_resumed_run_continues_exactly_like_an_unbroken_one() {
    for architecture in architectures() {
        let three_epochs = quick_config(architecture.clone(), 3);
        let unbroken = tempfile::tempdir().unwrap();
        let expected = train_in(unbroken.path(), &three_epochs, false).unwrap();
        let broken = tempfile::tempdir().unwrap();
        train_in(broken.path(), &quick_config(architecture, 2), false).unwrap();
        let err = train_in(broken.path(), &three_epochs, false).unwrap_err();
        assert!(err.to_string().contains("--resume"), "{err}");
        let resumed = train_in(broken.path(), &three_epochs, true).unwrap();
        assert_eq!(resumed.len(), 1);
        let (last, again) = (&expected[2], &resumed[0]);
        assert_eq!(again.epoch, 2);
        assert_eq!(again.train_cost_mean_s, last.train_cost_mean_s);
        assert_eq!(again.validation_mean_s, last.validation_mean_s);
        assert_eq!(again.baseline, last.baseline);
    }
}
