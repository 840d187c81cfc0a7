use super::*;
use crate::interfaces::cdr;
use crate::interfaces::messages::{ClusterReport, Header, Point};
use crate::interfaces::schemas;

fn report(id: u32) -> ClusterReport {
    ClusterReport {
        header: Header {
            frame_id: "map".into(),
            ..Header::default()
        },
        cluster_id: id,
        position: Point {
            x: 1.0,
            y: 2.0,
            z: 0.0,
        },
        node_count: 5,
        action: ClusterReport::ACTION_UPSERT,
    }
}

#[test]
fn rotates_by_size_and_lists_every_file() {
    let dir = tempfile::tempdir().unwrap();
    let topics = vec![TopicSpec {
        name: "/uav/cluster_reports".into(),
        type_name: "uav_aoi_planner/msg/ClusterReport".into(),
        schema: schemas::cluster_report(),
        offered_qos: offered_qos_yaml(10, false, false),
    }];
    let mut recorder = Recorder::create(dir.path(), "run", topics, 1000).unwrap();
    for i in 0..100u32 {
        let cdr = cdr::encode(&report(i)).unwrap();
        recorder
            .record(0, 1_000_000_000 + u64::from(i), &cdr)
            .unwrap();
        if i % 10 == 9 {
            recorder.checkpoint().unwrap();
        }
    }
    let folder = recorder.finish().unwrap();
    let mut files: Vec<String> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".mcap"))
        .collect();
    files.sort();
    assert!(files.len() > 1, "{files:?}");
    let metadata = std::fs::read_to_string(folder.join("metadata.yaml")).unwrap();
    let yaml: serde_norway::Value = serde_norway::from_str(&metadata).unwrap();
    let info = &yaml["rosbag2_bagfile_information"];
    assert_eq!(info["message_count"].as_u64(), Some(100));
    assert_eq!(
        info["relative_file_paths"].as_sequence().unwrap().len(),
        files.len()
    );
    let mut total = 0;
    for name in &files {
        let bytes = std::fs::read(folder.join(name)).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        total += summary.stats.unwrap().message_count;
        let header = mcap::read::LinearReader::new(&bytes)
            .unwrap()
            .next()
            .unwrap()
            .unwrap();
        assert!(matches!(header, mcap::records::Record::Header(h) if h.profile == "ros2"));
    }
    assert_eq!(total, 100);
}

/// The plan input records of an MCAP file, in order.
fn plan_inputs(path: &Path) -> Vec<BTreeMap<String, String>> {
    let bytes = std::fs::read(path).unwrap();
    mcap::read::ChunkFlattener::new(&bytes)
        .unwrap()
        .filter_map(|record| match record.unwrap() {
            mcap::records::Record::Metadata(m) if m.name == PLAN_INPUT_RECORD => Some(m.metadata),
            _ => None,
        })
        .collect()
}

#[test]
fn inputs_equal_to_the_last_logged_in_the_file_name_their_plan() {
    let dir = tempfile::tempdir().unwrap();
    let mut recorder = Recorder::create(dir.path(), "run", report_topic(), 1000).unwrap();
    let input = |seed| PlanInput {
        instance: crate::instance::InstanceDistribution::default().generate(5, seed),
        params: crate::params::Params::default(),
        uav_states: vec![None],
        lost: Vec::new(),
    };
    let (a, b) = (input(1), input(2));
    for (plan_seq, logged, improving) in [
        (1, &a, Some(0)),
        (2, &a, Some(1)),
        (3, &a, None),
        (4, &b, None),
        (5, &a, None),
    ] {
        recorder
            .record_plan_input(plan_seq, logged, improving)
            .unwrap();
    }
    // A full file: the next one logs its first inputs in full again.
    for i in 0..40 {
        recorder
            .record(0, 1_000 + i, &cdr::encode(&report(i as u32)).unwrap())
            .unwrap();
    }
    recorder.checkpoint().unwrap();
    recorder.record_plan_input(6, &a, None).unwrap();
    let folder = recorder.finish().unwrap();

    let first = plan_inputs(&folder.join("run_0.mcap"));
    let same_as: Vec<Option<&str>> = first
        .iter()
        .map(|m| m.get(PLAN_INPUT_SAME_AS).map(String::as_str))
        .collect();
    assert_eq!(same_as, [None, Some("1"), Some("1"), None, None]);
    assert_eq!(
        first[1].get(PLAN_INPUT_IMPROVING).map(String::as_str),
        Some("1")
    );
    let in_full_or_named = |m: &BTreeMap<String, String>| {
        m.contains_key("instance") != m.contains_key(PLAN_INPUT_SAME_AS)
    };
    assert!(first.iter().all(in_full_or_named));
    let second = plan_inputs(&folder.join("run_1.mcap"));
    assert_eq!(second.len(), 1);
    assert_eq!(second[0]["plan_seq"], "6");
    assert!(second[0].contains_key("instance"), "{:?}", second[0]);
}

fn report_topic() -> Vec<TopicSpec> {
    vec![TopicSpec {
        name: "/uav/cluster_reports".into(),
        type_name: "uav_aoi_planner/msg/ClusterReport".into(),
        schema: schemas::cluster_report(),
        offered_qos: offered_qos_yaml(10, false, false),
    }]
}

/// Message count of an MCAP file read up to its first unreadable record.
fn readable_messages(path: &Path) -> usize {
    let bytes = std::fs::read(path).unwrap();
    mcap::read::ChunkFlattener::new(&bytes)
        .unwrap()
        .map_while(Result::ok)
        .filter(|r| matches!(r, mcap::records::Record::Message { .. }))
        .count()
}

/// The next file cannot be opened (its name is taken by a folder) or its disk is full (a
/// link to /dev/full): the full file stays in use, and a later checkpoint rotates.
#[test]
fn rotation_that_cannot_open_the_next_file_keeps_the_old_one() {
    type Blocker = fn(&Path) -> std::io::Result<()>;
    let blockers: [(Blocker, &str); 2] = [
        (|path| std::fs::create_dir(path), "run_1.mcap"),
        (
            |path| std::os::unix::fs::symlink("/dev/full", path),
            "run_2.mcap",
        ),
    ];
    for (block, resumed_in) in blockers {
        let dir = tempfile::tempdir().unwrap();
        let mut recorder = Recorder::create(dir.path(), "run", report_topic(), 1).unwrap();
        let blocker = dir.path().join("run/run_1.mcap");
        block(&blocker).unwrap();
        let cdr = cdr::encode(&report(1)).unwrap();
        recorder.record(0, 1, &cdr).unwrap();
        assert!(recorder.checkpoint().is_err(), "run_1.mcap cannot be used");
        assert!(recorder.is_recording(), "the full file stays in use");
        recorder.record(0, 2, &cdr).unwrap();
        if blocker.is_dir() {
            std::fs::remove_dir(&blocker).unwrap();
        }
        recorder.checkpoint().unwrap();
        recorder.record(0, 3, &cdr).unwrap();
        let folder = recorder.finish().unwrap();
        assert_eq!(readable_messages(&folder.join("run_0.mcap")), 2);
        assert_eq!(readable_messages(&folder.join(resumed_in)), 1);
        let metadata = std::fs::read_to_string(folder.join("metadata.yaml")).unwrap();
        assert!(metadata.contains("message_count: 3"), "{metadata}");
        assert!(metadata.contains(resumed_in), "{metadata}");
    }
}
