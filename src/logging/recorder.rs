//! The node's MCAP recording: a rosbag2-style folder (`metadata.yaml` plus numbered `.mcap`
//! files, ROS 2 profile, `ros2msg` schemas, CDR messages, zstd chunks, statistics and summary)
//! holding every report received and every plan published, and, as MCAP metadata records, the
//! instance and parameters of each plan so that `replay` can reproduce it.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::rosbag2::{metadata_yaml, FileSummary, TopicSummary};
use crate::interfaces::plan_input::PlanInput;

/// Name of the metadata record that carries one plan's inputs.
pub(crate) const PLAN_INPUT_RECORD: &str = "uav_aoi_planner/plan_input";
/// Its key for the `uav_state` the plan came from (JSON `StateRef`; absent: none).
pub(crate) const PLAN_INPUT_UAV_STATE: &str = "uav_state";
/// Fleet mode: its key for the states of the UAVs planned (JSON list of `StateRef` or null, in
/// the order of the instance's `uavs`), instead of `uav_state`.
pub(crate) const PLAN_INPUT_UAV_STATES: &str = "uav_states";
/// Fleet mode: its key for the UAVs left out (JSON list of `LostUav`).
pub(crate) const PLAN_INPUT_LOST_UAVS: &str = "lost_uavs";
/// Anytime planning: its key for which of the job's improving plans this is (0: the first);
/// absent: the final plan.
pub(crate) const PLAN_INPUT_IMPROVING: &str = "improving";
/// Its key, instead of the instance, parameters and states, when they are those of an earlier
/// plan of the same file: that plan's `plan_seq`. So a job's anytime plans (and a re-plan of
/// unchanged inputs) log their inputs once, and each file still replays on its own.
pub(crate) const PLAN_INPUT_SAME_AS: &str = "inputs_of";

/// MCAP chunks of at most this many bytes: a chunk is the unit that survives a crash.
const CHUNK_BYTES: u64 = 256 * 1024;

#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecorderError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: MCAP: {source}")]
    Mcap {
        path: PathBuf,
        source: mcap::McapError,
    },
    #[error("cannot record a message")]
    Cdr(#[from] crate::interfaces::cdr::CdrError),
    #[error("cannot encode a plan input as JSON")]
    Json(#[from] serde_json::Error),
    #[error("cannot write metadata.yaml")]
    Metadata(#[from] serde_norway::Error),
    #[error("no recording file is open since a write error; the next checkpoint opens one")]
    NoOpenFile,
    #[error("no recorded topic with index {0}")]
    UnknownTopic(usize),
}

/// How every MCAP file of the project is written: ROS 2 profile, zstd chunks, full summary.
pub(crate) fn mcap_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("uav_aoi_planner ", env!("CARGO_PKG_VERSION")))
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(CHUNK_BYTES))
}

/// One recorded topic.
#[derive(Debug, Clone)]
pub struct TopicSpec {
    /// Fully qualified topic name (`/uav/plan`).
    pub name: String,
    /// ROS type (`uav_aoi_planner/msg/Plan`).
    pub type_name: String,
    /// `ros2msg` schema text with dependencies.
    pub schema: String,
    /// rosbag2's `offered_qos_profiles` YAML for the topic.
    pub offered_qos: String,
}

/// rosbag2's YAML for one offered QoS profile (history keep-last, reliable or best effort, the durability
/// given, everything else at ROS defaults).
pub(crate) fn offered_qos_yaml(depth: usize, transient_local: bool, best_effort: bool) -> String {
    let infinite = "\n    sec: 2147483647\n    nsec: 4294967295";
    format!(
        "- history: 1\n  depth: {depth}\n  reliability: {}\n  durability: {}\n  deadline:{infinite}\n  \
         lifespan:{infinite}\n  liveliness: 1\n  liveliness_lease_duration:{infinite}\n  \
         avoid_ros_namespace_conventions: false",
        if best_effort { 2 } else { 1 },
        if transient_local { 1 } else { 2 }
    )
}

struct OpenFile {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: Vec<u16>,
    payload_bytes: u64,
    first_ns: Option<u64>,
    last_ns: u64,
    messages: u64,
    /// The inputs last logged in full in this file, and the plan they were logged with.
    last_input: Option<(u32, PlanInput)>,
}

impl OpenFile {
    /// Counts one message of `bytes` at `time_ns`.
    fn count(&mut self, bytes: usize, time_ns: u64) {
        self.payload_bytes += bytes as u64;
        self.first_ns.get_or_insert(time_ns);
        self.last_ns = self.last_ns.max(time_ns);
        self.messages += 1;
    }

    fn summary(&self) -> FileSummary {
        FileSummary {
            name: file_name(&self.path),
            first_ns: self.first_ns.unwrap_or(0),
            last_ns: self.last_ns,
            messages: self.messages,
        }
    }
}

/// A recording in progress. A write error never stops the caller: the file it hit is abandoned
/// (what was flushed before stays readable, `recover` finishes it), messages are dropped and
/// counted until the next `checkpoint` opens a fresh file, and every call reports the error so
/// that the caller can log it.
pub struct Recorder {
    folder: PathBuf,
    stem: String,
    topics: Vec<TopicSpec>,
    max_file_bytes: u64,
    /// `None` after a write error, until a checkpoint opens the next file.
    current: Option<OpenFile>,
    closed: Vec<FileSummary>,
    /// Number of the next file. A number is used up once a file of it was created (an
    /// abandoned or half-written file keeps it), so no file of the recording is overwritten; a
    /// failed create leaves it for the retry.
    next_file: usize,
    per_topic_messages: Vec<u64>,
    sequence: u32,
    dropped_messages: u64,
}

impl Recorder {
    /// Creates `log_dir/<stem>/` and its first file `<stem>_0.mcap`.
    pub fn create(
        log_dir: &Path,
        stem: &str,
        topics: Vec<TopicSpec>,
        max_file_bytes: u64,
    ) -> Result<Self, RecorderError> {
        let folder = log_dir.join(stem);
        std::fs::create_dir_all(&folder).map_err(|source| RecorderError::Io {
            path: folder.clone(),
            source,
        })?;
        let mut recorder = Self {
            folder,
            stem: stem.to_owned(),
            per_topic_messages: vec![0; topics.len()],
            topics,
            max_file_bytes,
            current: None,
            closed: Vec::new(),
            next_file: 0,
            sequence: 0,
            dropped_messages: 0,
        };
        recorder.current = Some(recorder.open_next()?);
        recorder.write_metadata_yaml()?;
        Ok(recorder)
    }

    /// The recording's folder, `log_dir/<stem>/`.
    pub fn folder(&self) -> &Path {
        &self.folder
    }

    /// Messages dropped because no file was open (after a write error).
    pub(crate) fn dropped_messages(&self) -> u64 {
        self.dropped_messages
    }

    /// Whether a file is open, i.e. messages are being recorded.
    pub(crate) fn is_recording(&self) -> bool {
        self.current.is_some()
    }

    /// Opens the next numbered file with every topic's schema and channel.
    fn open_next(&mut self) -> Result<OpenFile, RecorderError> {
        let path = self
            .folder
            .join(format!("{}_{}.mcap", self.stem, self.next_file));
        let mcap_error = |source| RecorderError::Mcap {
            path: path.clone(),
            source,
        };
        let io_error = |source| RecorderError::Io {
            path: path.clone(),
            source,
        };
        let file = File::create(&path).map_err(io_error)?;
        self.next_file += 1;
        // The new file's name must survive a power loss as metadata.yaml (which lists it) does.
        crate::atomic_file::sync_folder_of(&path).map_err(io_error)?;
        let mut writer = mcap_options()
            .create(BufWriter::new(file))
            .map_err(mcap_error)?;
        let mut channels = Vec::with_capacity(self.topics.len());
        for topic in &self.topics {
            let schema = writer
                .add_schema(&topic.type_name, "ros2msg", topic.schema.as_bytes())
                .map_err(mcap_error)?;
            let metadata =
                BTreeMap::from([("offered_qos_profiles".to_owned(), topic.offered_qos.clone())]);
            channels.push(
                writer
                    .add_channel(schema, &topic.name, "cdr", &metadata)
                    .map_err(mcap_error)?,
            );
        }
        Ok(OpenFile {
            path,
            writer,
            channels,
            payload_bytes: 0,
            first_ns: None,
            last_ns: 0,
            messages: 0,
            last_input: None,
        })
    }

    /// Gives up the current file after a write error: it is listed with what it holds, and
    /// nothing more is written to it. Dropping its writer makes one attempt to finish it (the
    /// mcap crate's `Drop`); whatever that leaves, the chunks flushed before stay readable.
    fn abandon_current(&mut self) {
        if let Some(file) = self.current.take() {
            if file.messages == 0 {
                // A retry that failed before it held anything: no trace, and the next retry
                // takes its number, so a disk that stays full does not fill the folder.
                let path = file.path.clone();
                drop(file);
                let _ = std::fs::remove_file(path);
                self.next_file -= 1;
            } else {
                self.closed.push(file.summary());
            }
        }
    }

    /// The open file, or the error that says there is none (messages are dropped meanwhile).
    fn open_file(&mut self) -> Result<&mut OpenFile, RecorderError> {
        if self.current.is_none() {
            self.dropped_messages += 1;
        }
        self.current.as_mut().ok_or(RecorderError::NoOpenFile)
    }

    /// Records one message of topic `topic` (an index into the specs) received or sent at
    /// `time_ns` (ns since the epoch).
    pub fn record(&mut self, topic: usize, time_ns: u64, cdr: &[u8]) -> Result<(), RecorderError> {
        self.sequence = self.sequence.wrapping_add(1);
        let sequence = self.sequence;
        let file = self.open_file()?;
        let channel_id = *file
            .channels
            .get(topic)
            .ok_or(RecorderError::UnknownTopic(topic))?;
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: time_ns,
            publish_time: time_ns,
        };
        if let Err(source) = file.writer.write_to_known_channel(&header, cdr) {
            let path = file.path.clone();
            self.abandon_current();
            return Err(RecorderError::Mcap { path, source });
        }
        file.count(cdr.len(), time_ns);
        self.per_topic_messages[topic] += 1;
        Ok(())
    }

    /// Records the inputs of plan `plan_seq` as a metadata record: the instance (with the UAV's
    /// state, or the fleet), the parameters, which `uav_state` messages the states came from
    /// and, for an improving plan, its number among its job's (`improving`). Inputs equal to
    /// the last ones logged in full in this file are logged as a reference to them
    /// (`PLAN_INPUT_SAME_AS`).
    pub(crate) fn record_plan_input(
        &mut self,
        plan_seq: u32,
        input: &PlanInput,
        improving: Option<u32>,
    ) -> Result<(), RecorderError> {
        let file = self.open_file()?;
        let same_as = file
            .last_input
            .as_ref()
            .filter(|(_, last)| last == input)
            .map(|(seq, _)| *seq);
        let mut metadata = mcap::records::Metadata {
            name: PLAN_INPUT_RECORD.to_owned(),
            metadata: BTreeMap::from([
                ("plan_seq".to_owned(), plan_seq.to_string()),
                (
                    "planner".to_owned(),
                    concat!("uav_aoi_planner ", env!("CARGO_PKG_VERSION")).to_owned(),
                ),
            ]),
        };
        let mut insert = |key: &str, json: String| metadata.metadata.insert(key.to_owned(), json);
        if let Some(improving) = improving {
            insert(PLAN_INPUT_IMPROVING, improving.to_string());
        }
        match same_as {
            Some(earlier) => {
                insert(PLAN_INPUT_SAME_AS, earlier.to_string());
            }
            None => {
                insert("instance", serde_json::to_string(&input.instance)?);
                insert("params", serde_json::to_string(&input.params)?);
                match input.instance.uavs {
                    Some(_) => {
                        insert(
                            PLAN_INPUT_UAV_STATES,
                            serde_json::to_string(&input.uav_states)?,
                        );
                        insert(PLAN_INPUT_LOST_UAVS, serde_json::to_string(&input.lost)?);
                    }
                    None => {
                        if let Some(state) = input.uav_states.first().copied().flatten() {
                            insert(PLAN_INPUT_UAV_STATE, serde_json::to_string(&state)?);
                        }
                    }
                }
            }
        }
        if let Err(source) = file.writer.write_metadata(&metadata) {
            let path = file.path.clone();
            self.abandon_current();
            return Err(RecorderError::Mcap { path, source });
        }
        if same_as.is_none() {
            file.last_input = Some((plan_seq, input.clone()));
        }
        Ok(())
    }

    /// Makes what was recorded durable: closes the chunk, flushes the file, rotates if full,
    /// and rewrites `metadata.yaml`. After a write error this is where recording resumes, in
    /// a new file. Rotation opens the new file before it finishes the old one, so a failure
    /// to open keeps the old file in use (and is retried at the next checkpoint).
    pub fn checkpoint(&mut self) -> Result<(), RecorderError> {
        match self.current.as_mut() {
            None => self.current = Some(self.open_next()?),
            Some(file) => {
                if let Err(source) = file.writer.flush() {
                    let path = file.path.clone();
                    self.abandon_current();
                    return Err(RecorderError::Mcap { path, source });
                }
                if file.payload_bytes >= self.max_file_bytes {
                    let next = self.open_next()?;
                    if let Some(full) = self.current.replace(next) {
                        self.finish_file(full)?;
                    }
                }
            }
        }
        self.write_metadata_yaml()
    }

    /// Writes a file's summary and footer and lists it as closed.
    fn finish_file(&mut self, mut file: OpenFile) -> Result<(), RecorderError> {
        let finished = file.writer.finish();
        self.closed.push(file.summary());
        finished.map_err(|source| RecorderError::Mcap {
            path: file.path.clone(),
            source,
        })?;
        Ok(())
    }

    /// Finishes the last file (summary, statistics, footer) and writes `metadata.yaml`.
    pub fn finish(mut self) -> Result<PathBuf, RecorderError> {
        if let Some(file) = self.current.take() {
            self.finish_file(file)?;
        }
        self.write_metadata_yaml()?;
        Ok(self.folder.clone())
    }

    /// rosbag2's `metadata.yaml`, so `ros2 bag info` and `ros2 bag play` accept the folder.
    fn write_metadata_yaml(&self) -> Result<(), RecorderError> {
        let mut files = self.closed.clone();
        files.extend(self.current.as_ref().map(OpenFile::summary));
        let topics: Vec<TopicSummary> = self
            .topics
            .iter()
            .zip(&self.per_topic_messages)
            .map(|(topic, &messages)| TopicSummary {
                name: &topic.name,
                type_name: &topic.type_name,
                offered_qos: &topic.offered_qos,
                messages,
            })
            .collect();
        let yaml = metadata_yaml(&topics, &files)?;
        let path = self.folder.join("metadata.yaml");
        crate::atomic_file::write(&path, yaml.as_bytes())
            .map_err(|source| RecorderError::Io { path, source })
    }
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .expect("recording files have names")
        .to_string_lossy()
        .into_owned()
}

#[cfg(test)]
mod tests;
