//! What the node leaves in its `log_dir`: recording folders (each with one `.mcap` file and
//! its `metadata.yaml`) beside the world state file.

use std::path::{Path, PathBuf};

/// The recording folders under `log_dir`.
pub fn folders(log_dir: &Path) -> Vec<PathBuf> {
    (std::fs::read_dir(log_dir).unwrap())
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.is_dir())
        .collect()
}

/// The one `.mcap` file of the recording folder `folder`.
pub fn mcap_in(folder: &Path) -> PathBuf {
    assert!(folder.join("metadata.yaml").exists(), "{folder:?}");
    let files: Vec<_> = (std::fs::read_dir(folder).unwrap())
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == "mcap"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    files[0].clone()
}

/// The one `.mcap` file of the one recording under `log_dir`.
pub fn only_file(log_dir: &Path) -> PathBuf {
    let folders = folders(log_dir);
    assert_eq!(folders.len(), 1, "{folders:?}");
    mcap_in(&folders[0])
}

/// Every message on `topic` of the MCAP file `recording`, decoded, in order.
pub fn messages_on<M: serde::de::DeserializeOwned>(recording: &Path, topic: &str) -> Vec<M> {
    let bytes = std::fs::read(recording).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|message| message.unwrap())
        .filter(|message| message.channel.topic == topic)
        .map(|message| uav_aoi_planner::interfaces::cdr::decode(&message.data).unwrap())
        .collect()
}

/// `recording` replayed: every plan made again alike, and every decision (the session's turns)
/// made again; the report, for the counts the caller expects.
pub fn replayed_alike(recording: &Path) -> uav_aoi_planner::logging::replay::ReplayReport {
    let report = uav_aoi_planner::logging::replay::replay(recording).unwrap();
    assert!(report.differences.is_empty(), "{:?}", report.differences);
    assert!(
        report.turns_checked > 0,
        "every decision made again: {report:?}"
    );
    report
}
