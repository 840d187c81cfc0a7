//! The run folder: `training.json`, `validation.csv`, and the checkpoint a resumed run
//! continues from (swapped into place atomically, with both optimizers' state).

use super::*;

pub(super) fn folder_error(path: &Path, reason: impl std::fmt::Display) -> TrainingError {
    TrainingError::RunFolder {
        path: path.to_owned(),
        reason: reason.to_string(),
    }
}

pub(super) fn prepare_fresh_folder(
    config: &TrainingConfig,
    folder: &Path,
) -> Result<(), TrainingError> {
    if crate::atomic_file::existing_folder(&folder.join("checkpoint")).is_some() {
        return Err(folder_error(
            folder,
            "holds a checkpoint already: pass --resume to continue it, or choose a new folder",
        ));
    }
    std::fs::create_dir_all(folder).map_err(|e| folder_error(folder, e))?;
    save_training_config(config, folder)?;
    // Empty until the first epoch's row brings the header.
    let csv = folder.join("validation.csv");
    std::fs::write(&csv, "").map_err(|e| folder_error(&csv, e))
}

/// `training.json`: what the run was started (or last resumed) with.
pub(super) fn save_training_config(
    config: &TrainingConfig,
    folder: &Path,
) -> Result<(), TrainingError> {
    let path = folder.join("training.json");
    config.save(&path).map_err(|e| folder_error(&path, e))
}

pub(super) fn append_csv_row(path: &Path, report: &EpochReport) -> Result<(), TrainingError> {
    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| folder_error(path, e))?;
    let empty = file.metadata().map_err(|e| folder_error(path, e))?.len() == 0;
    let mut csv = csv::WriterBuilder::new()
        .has_headers(empty)
        .from_writer(file);
    csv.serialize(ValidationRow::from(report))
        .and_then(|()| csv.flush().map_err(csv::Error::from))
        .map_err(|e| folder_error(path, e))
}

pub(super) fn save_checkpoint<C: NetworkConfig, B: Baseline<C>>(
    setup: &Setup<C>,
    checkpoint: &Path,
    model: &C::Network,
    baseline: &B,
    optimizer: &ModuleOptimizer,
    state: &TrainingState,
) -> Result<(), TrainingError> {
    // Written beside and swapped into place, so a run killed mid-save keeps the last checkpoint.
    let staging = checkpoint.with_extension("partial");
    let _ = std::fs::remove_dir_all(&staging);
    save_network(setup.network, model.clone(), &staging)?;
    baseline.save(setup, &staging)?;
    save_optimizer(optimizer, &staging.join(OPTIMIZER_FILE))?;
    let state_path = staging.join("state.json");
    let json = serde_json::to_string_pretty(state).map_err(|e| folder_error(&state_path, e))?;
    std::fs::write(&state_path, json).map_err(|e| folder_error(&state_path, e))?;
    crate::atomic_file::replace_folder(&staging, checkpoint)
        .map_err(|e| folder_error(checkpoint, e))
}

/// The policy's Adam state in a checkpoint.
pub(super) const OPTIMIZER_FILE: &str = "optimizer.bpk";

pub(super) fn save_optimizer(
    optimizer: &ModuleOptimizer,
    path: &Path,
) -> Result<(), TrainingError> {
    optimizer.save(path).map_err(|e| folder_error(path, e))
}

pub(super) fn load_optimizer(path: &Path) -> Result<ModuleOptimizer, TrainingError> {
    AdamConfig::new()
        .init()
        .load(path)
        .map_err(|e| folder_error(path, e))
}

pub(super) type Restored<C, B> = (
    <C as NetworkConfig>::Network,
    B,
    ModuleOptimizer,
    TrainingState,
);

pub(super) fn load_checkpoint<C: NetworkConfig, B: Baseline<C>>(
    setup: &Setup<C>,
    checkpoint: &Path,
) -> Result<Restored<C, B>, TrainingError> {
    let trained = Trained::<C>::load_as(checkpoint, setup.network, &setup.training_device)?;
    let baseline = B::load(setup, checkpoint)?;
    let optimizer = load_optimizer(&checkpoint.join(OPTIMIZER_FILE))?;
    let state_path = checkpoint.join("state.json");
    let text = std::fs::read_to_string(&state_path).map_err(|e| folder_error(&state_path, e))?;
    let state = serde_json::from_str(&text).map_err(|e| folder_error(&state_path, e))?;
    Ok((trained.network, baseline, optimizer, state))
}

/// Reads a run's `training.json` (what `--resume` continues).
pub fn load_training_config(folder: &Path) -> Result<TrainingConfig, TrainingError> {
    let path = folder.join("training.json");
    TrainingConfig::load(&path).map_err(|e| folder_error(&path, e))
}
