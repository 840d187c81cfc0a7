//! rosbag2's `metadata.yaml` (version 5, storage `mcap`) as serde structs, so that `ros2 bag
//! info` and `ros2 bag play` accept a recording folder.

use serde::Serialize;

/// One file of a recording as `metadata.yaml` lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct FileSummary {
    pub name: String,
    pub first_ns: u64,
    pub last_ns: u64,
    pub messages: u64,
}

/// One topic of a recording as `metadata.yaml` lists it.
pub struct TopicSummary<'a> {
    pub name: &'a str,
    pub type_name: &'a str,
    /// rosbag2's `offered_qos_profiles` YAML.
    pub offered_qos: &'a str,
    pub messages: u64,
}

#[derive(Serialize)]
struct Metadata<'a> {
    rosbag2_bagfile_information: BagInformation<'a>,
}

#[derive(Serialize)]
struct BagInformation<'a> {
    version: u32,
    storage_identifier: &'static str,
    duration: Nanoseconds,
    starting_time: SinceEpoch,
    message_count: u64,
    topics_with_message_count: Vec<TopicWithCount<'a>>,
    compression_format: &'static str,
    compression_mode: &'static str,
    relative_file_paths: Vec<&'a str>,
    files: Vec<FileInformation<'a>>,
}

#[derive(Serialize)]
struct Nanoseconds {
    nanoseconds: u64,
}

#[derive(Serialize)]
struct SinceEpoch {
    nanoseconds_since_epoch: u64,
}

#[derive(Serialize)]
struct TopicWithCount<'a> {
    topic_metadata: TopicMetadata<'a>,
    message_count: u64,
}

#[derive(Serialize)]
struct TopicMetadata<'a> {
    name: &'a str,
    #[serde(rename = "type")]
    type_name: &'a str,
    serialization_format: &'static str,
    offered_qos_profiles: &'a str,
}

#[derive(Serialize)]
struct FileInformation<'a> {
    path: &'a str,
    starting_time: SinceEpoch,
    duration: Nanoseconds,
    message_count: u64,
}

/// The text of `metadata.yaml` for `topics` recorded into `files`.
pub(crate) fn metadata_yaml(
    topics: &[TopicSummary],
    files: &[FileSummary],
) -> Result<String, serde_norway::Error> {
    let starts = files.iter().filter(|f| f.messages > 0).map(|f| f.first_ns);
    let start_ns = starts.min().unwrap_or(0);
    let end_ns = files
        .iter()
        .map(|f| f.last_ns)
        .max()
        .unwrap_or(0)
        .max(start_ns);
    let information = BagInformation {
        version: 5,
        storage_identifier: "mcap",
        duration: Nanoseconds {
            nanoseconds: end_ns - start_ns,
        },
        starting_time: SinceEpoch {
            nanoseconds_since_epoch: start_ns,
        },
        message_count: files.iter().map(|f| f.messages).sum(),
        topics_with_message_count: topics
            .iter()
            .map(|topic| TopicWithCount {
                topic_metadata: TopicMetadata {
                    name: topic.name,
                    type_name: topic.type_name,
                    serialization_format: "cdr",
                    offered_qos_profiles: topic.offered_qos,
                },
                message_count: topic.messages,
            })
            .collect(),
        compression_format: "",
        compression_mode: "",
        relative_file_paths: files.iter().map(|f| f.name.as_str()).collect(),
        files: files
            .iter()
            .map(|file| {
                // An empty file starts with the recording.
                let first = if file.messages > 0 {
                    file.first_ns
                } else {
                    start_ns
                };
                FileInformation {
                    path: &file.name,
                    starting_time: SinceEpoch {
                        nanoseconds_since_epoch: first,
                    },
                    duration: Nanoseconds {
                        nanoseconds: file.last_ns.max(first) - first,
                    },
                    message_count: file.messages,
                }
            })
            .collect(),
    };
    serde_norway::to_string(&Metadata {
        rosbag2_bagfile_information: information,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn totals_and_the_qos_text_survive_a_yaml_round_trip() {
        let qos = "- history: 1\n  depth: 1";
        let topics = [TopicSummary {
            name: "/uav/plan",
            type_name: "uav_aoi_planner/msg/Plan",
            offered_qos: qos,
            messages: 3,
        }];
        let files = [
            FileSummary {
                name: "run_0.mcap".into(),
                first_ns: 100,
                last_ns: 250,
                messages: 2,
            },
            FileSummary {
                name: "run_1.mcap".into(),
                first_ns: 0,
                last_ns: 400,
                messages: 1,
            },
        ];
        let text = metadata_yaml(&topics, &files).unwrap();
        let yaml: serde_norway::Value = serde_norway::from_str(&text).unwrap();
        let info = &yaml["rosbag2_bagfile_information"];
        assert_eq!(info["message_count"].as_u64(), Some(3));
        assert_eq!(info["duration"]["nanoseconds"].as_u64(), Some(400));
        let topic = &info["topics_with_message_count"][0]["topic_metadata"];
        assert_eq!(topic["offered_qos_profiles"].as_str(), Some(qos));
        assert_eq!(topic["type"].as_str(), Some("uav_aoi_planner/msg/Plan"));
        assert_eq!(info["relative_file_paths"][1].as_str(), Some("run_1.mcap"));
    }
}
