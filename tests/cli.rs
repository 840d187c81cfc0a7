//! The `uav-aoi-planner` binary end to end: generation, planning, and every kind of bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use uav_aoi_planner::params::PlannerParams;
use uav_aoi_planner::progress::Progress;
use uav_aoi_planner::{Instance, Params, Plan, PlanStatus, Planner};

fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_uav-aoi-planner"))
}

fn run(args: &[&str]) -> Output {
    binary().args(args).output().expect("the binary starts")
}

fn stderr_of(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn generate(dir: &Path, clusters: usize, seed: u64) -> PathBuf {
    let path = dir.join(format!("m{clusters}_s{seed}.json"));
    let output = run(&[
        "gen",
        "--clusters",
        &clusters.to_string(),
        "--seed",
        &seed.to_string(),
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr_of(&output));
    path
}

#[test]
fn gen_is_reproducible() {
    let dir = tempfile::tempdir().unwrap();
    let a = std::fs::read(generate(dir.path(), 12, 5)).unwrap();
    let stdout = run(&["gen", "--clusters", "12", "--seed", "5"]).stdout;
    assert_eq!(a, stdout);
    let other = std::fs::read(generate(dir.path(), 12, 6)).unwrap();
    assert_ne!(a, other);
    let instance = Instance::from_json_str(std::str::from_utf8(&a).unwrap()).unwrap();
    assert_eq!(instance.clusters.len(), 12);
}

#[test]
fn every_strategy_plans_a_valid_flight() {
    let dir = tempfile::tempdir().unwrap();
    let instance_path = generate(dir.path(), 9, 77);
    let instance = Instance::from_json_file(&instance_path).unwrap();
    let params_path = write(
        dir.path(),
        "params.yaml",
        "uav_aoi_planner:\n  ros__parameters:\n    ga_iterations: 500\n",
    );
    let mut totals = Vec::new();
    for strategy in [
        "exact",
        "ls",
        "ga",
        "sa",
        "greedy",
        "sampling",
        "beam",
        "sampling-ls",
        "ptr-greedy",
        "ptr-sampling",
        "reconstruct",
    ] {
        let out = dir.path().join(format!("plan_{strategy}.json"));
        let output = run(&[
            "plan",
            "--instance",
            instance_path.to_str().unwrap(),
            "--strategy",
            strategy,
            "--params-file",
            params_path.to_str().unwrap(),
            "--seed",
            "3",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            output.status.success(),
            "{strategy}: {}",
            stderr_of(&output)
        );
        let plan: Plan = read_json(&out);
        assert_eq!(plan.status, PlanStatus::Ok);
        assert_eq!(plan.strategy, strategy);
        let params = Params {
            planner: PlannerParams {
                ga_iterations: 500,
                ..PlannerParams::default()
            },
            ..Params::default()
        };
        plan.check_against(&instance, &params)
            .unwrap_or_else(|e| panic!("{strategy}: {e}"));
        totals.push(plan.total_aoi);
    }
    // exact is optimal: nothing beats it.
    assert!(
        totals.iter().all(|&t| t >= totals[0] * (1.0 - 1e-12)),
        "{totals:?}"
    );
}

#[test]
fn plan_goes_to_stdout_without_out() {
    let dir = tempfile::tempdir().unwrap();
    let instance_path = generate(dir.path(), 4, 1);
    let output = run(&["plan", "--instance", instance_path.to_str().unwrap()]);
    assert!(output.status.success());
    let plan: Plan = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(plan.waypoints.len(), 4);
    assert_eq!(plan.strategy, "reconstruct", "the default strategy");
}

#[test]
fn empty_instance_gives_no_clusters() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "empty.json",
        r#"{"start": {"x": 5.0, "y": 0.0}, "clusters": []}"#,
    );
    let output = run(&["plan", "--instance", path.to_str().unwrap()]);
    assert!(output.status.success());
    let plan: Plan = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(plan.status, PlanStatus::NoClusters);
    assert!(plan.waypoints.is_empty());
}

#[test]
fn impossible_snr_threshold_is_reported_infeasible() {
    let dir = tempfile::tempdir().unwrap();
    let instance_path = generate(dir.path(), 3, 1);
    let params = write(
        dir.path(),
        "p.yaml",
        "/**:\n  ros__parameters:\n    snr_threshold_db: 70.0\n",
    );
    let output = run(&[
        "plan",
        "--instance",
        instance_path.to_str().unwrap(),
        "--params-file",
        params.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(3));
    let plan: Plan = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(plan.status, PlanStatus::Infeasible);
    assert!(stderr_of(&output).contains("snr_threshold_db"));
}

#[test]
fn energy_budgets_from_gen_to_plan_and_bench() {
    let dir = tempfile::tempdir().unwrap();
    let budgeted = dir.path().join("budgeted.json");
    let output = run(&[
        "gen",
        "--clusters",
        "9",
        "--seed",
        "4",
        "--energy-budget-fraction",
        "0.6",
        "--out",
        budgeted.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let instance = Instance::from_json_file(&budgeted).unwrap();
    let free = Planner::new(Params::default())
        .unwrap()
        .plan(
            &Instance {
                uav: None,
                ..instance.clone()
            },
            &Progress::hidden(),
        )
        .unwrap();
    let budget_j = instance.uav.unwrap().energy_budget_j.unwrap();
    assert_eq!(budget_j, 0.6 * free.energy);
    let output = run(&[
        "plan",
        "--instance",
        budgeted.to_str().unwrap(),
        "--strategy",
        "ls",
    ]);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let plan: Plan = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(plan.status, PlanStatus::Partial);
    assert!(plan.energy <= budget_j && !plan.skipped_cluster_ids.is_empty());
    plan.check_against(
        &instance,
        &Params {
            planner: PlannerParams {
                strategy: uav_aoi_planner::Strategy::LocalSearch,
                ..PlannerParams::default()
            },
            ..Params::default()
        },
    )
    .unwrap();
    // A budget below the way home of a UAV in flight: infeasible, exit status 3.
    let mut stranded = instance.clone();
    stranded.uav = Some(uav_aoi_planner::instance::UavState {
        x: 3000.0,
        y: 3000.0,
        energy_budget_j: Some(10.0),
        ..Default::default()
    });
    let stranded_path = write(dir.path(), "stranded.json", &stranded.to_json_pretty());
    let output = run(&["plan", "--instance", stranded_path.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(3));
    assert!(
        stderr_of(&output).contains("flight home"),
        "{}",
        stderr_of(&output)
    );
    let csv = dir.path().join("energy.csv");
    let output = run(&[
        "bench",
        "--energy-budget-fractions",
        "0.5",
        "--clusters",
        "6",
        "--instances",
        "2",
        "--strategies",
        "ls",
        "--energy-csv",
        csv.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let table = String::from_utf8_lossy(&output.stdout);
    assert!(table.contains("| ls | 6 | 50 % | 2 |"), "{table}");
    let bad = run(&["gen", "--clusters", "3", "--energy-budget-fraction=-1"]);
    assert!(stderr_of(&bad).contains("--energy-budget-fraction: -1"));
}

/// Runs `plan` on a file holding `text` and checks for a clean failure whose single stderr line
/// names the file and contains every string of `expected`.
fn assert_rejected(file_name: &str, text: &str, extra_args: &[&str], expected: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), file_name, text);
    let mut args = vec!["plan", "--instance", path.to_str().unwrap()];
    args.extend_from_slice(extra_args);
    let output = run(&args);
    let stderr = stderr_of(&output);
    assert_eq!(output.status.code(), Some(1), "{file_name}: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    assert!(stderr.contains(file_name), "names the file: {stderr}");
    for fragment in expected {
        assert!(
            stderr.contains(fragment),
            "{file_name}: wanted {fragment:?} in {stderr}"
        );
    }
    assert!(output.stdout.is_empty());
}

const START: &str = r#""start": {"x": 0.0, "y": 0.0}"#;

#[test]
fn bad_instances_are_rejected_with_a_clear_line() {
    let cluster = |body: &str| format!(r#"{{{START}, "clusters": [{body}]}}"#);
    assert_rejected("not_json.json", "this is not json", &[], &["line 1 column"]);
    assert_rejected(
        "missing.json",
        &format!("{{{START}}}"),
        &[],
        &["missing field `clusters`"],
    );
    assert_rejected(
        "string.json",
        &cluster(r#"{"id": 1, "x": "east", "y": 0.0, "node_count": 5}"#),
        &[],
        &["clusters[0].x", "\"east\""],
    );
    assert_rejected(
        "negative.json",
        &cluster(r#"{"id": 1, "x": 1.0, "y": 0.0, "node_count": -3}"#),
        &[],
        &["clusters[0].node_count", "-3"],
    );
    assert_rejected(
        "duplicate.json",
        &cluster(
            r#"{"id": 4, "x": 1.0, "y": 0.0, "node_count": 3}, {"id": 4, "x": 2.0, "y": 0.0, "node_count": 3}"#,
        ),
        &[],
        &["clusters[1].id = 4", "duplicate"],
    );
    assert_rejected(
        "infinite.json",
        &cluster(r#"{"id": 1, "x": 1e400, "y": 0.0, "node_count": 3}"#),
        &[],
        &["clusters[0].x", "number out of range"],
    );
    assert_rejected(
        "off_map.json",
        &cluster(r#"{"id": 1, "x": 1e200, "y": 0.0, "node_count": 3}"#),
        &[],
        &["clusters[0].x", "outside the map", "map_extent_m"],
    );
    assert_rejected(
        "missing_field.json",
        &cluster(r#"{"id": 1, "x": 1.0, "node_count": 3}"#),
        &[],
        &["clusters[0]", "missing field `y`"],
    );
}

#[test]
fn bad_uav_states_are_rejected_with_a_clear_line() {
    let with_uav = |uav: &str| {
        format!(
            r#"{{{START}, "uav": {uav}, "clusters": [{{"id": 1, "x": 500.0, "y": 0.0, "node_count": 3}}]}}"#
        )
    };
    let cases = [
        (
            "uav_negative_count.json",
            r#"{"x": 1, "y": 2, "packets_on_board": -4}"#,
            &["uav.packets_on_board", "-4"][..],
        ),
        (
            "uav_negative_age.json",
            r#"{"x": 1, "y": 2, "packets_on_board": 4, "age_on_board_s": -1}"#,
            &["uav.age_on_board_s = -1"][..],
        ),
        (
            "uav_infinite.json",
            r#"{"x": 1e400, "y": 2}"#,
            &["uav.x", "number out of range"][..],
        ),
        (
            "uav_off_map.json",
            r#"{"x": 1e200, "y": 2}"#,
            &["uav.x", "outside the map"][..],
        ),
        (
            "uav_age_without_packets.json",
            r#"{"x": 1, "y": 2, "age_on_board_s": 7}"#,
            &["uav.age_on_board_s = 7", "packets_on_board is 0"][..],
        ),
        (
            "uav_oldest_over_sum.json",
            r#"{"x": 1, "y": 2, "packets_on_board": 2, "age_on_board_s": 5, "oldest_age_on_board_s": 9}"#,
            &["uav.oldest_age_on_board_s = 9"][..],
        ),
        (
            "uav_missing_y.json",
            r#"{"x": 1}"#,
            &["uav", "missing field `y`"][..],
        ),
    ];
    for (file_name, uav, expected) in cases {
        assert_rejected(file_name, &with_uav(uav), &[], expected);
    }
}

#[test]
fn plans_and_fleet_plans_are_drawn_as_maps() {
    let dir = tempfile::tempdir().unwrap();
    let instance = generate(dir.path(), 8, 3);
    let svg = dir.path().join("map.svg");
    let output = run(&[
        "plan",
        "--instance",
        instance.to_str().unwrap(),
        "--strategy",
        "exact",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.starts_with("<svg") && text.contains("total AoI"),
        "{}",
        &text[..200]
    );
    // One route line per UAV, in its own colour.
    let mut fleet: serde_json::Value = read_json(&instance);
    fleet["uavs"] = serde_json::json!([{"id": "north"}, {"id": "east", "x": 2000.0, "y": 100.0}]);
    let fleet_file = write(dir.path(), "fleet.json", &fleet.to_string());
    let fleet_svg = dir.path().join("fleet.svg");
    let output = run(&[
        "plan",
        "--instance",
        fleet_file.to_str().unwrap(),
        "--svg",
        fleet_svg.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let text = std::fs::read_to_string(&fleet_svg).unwrap();
    assert!(
        text.contains("north:") && text.contains("east:"),
        "legend names both UAVs"
    );
    let plan: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(plan["plans"].as_array().unwrap().len(), 2);
}

#[test]
fn a_mission_in_progress_is_planned_from_the_uav() {
    let dir = tempfile::tempdir().unwrap();
    // The spec's worked example of a mission in progress.
    let instance = r#"{"start": {"x": 0, "y": 0},
        "uav": {"x": 1500, "y": 500, "packets_on_board": 15, "age_on_board_s": 3000},
        "clusters": [{"id": 0, "x": 1000, "y": 0, "node_count": 10},
                     {"id": 1, "x": 1000, "y": 1000, "node_count": 20},
                     {"id": 2, "x": 0, "y": 1000, "node_count": 30}]}"#;
    let path = write(dir.path(), "in_flight.json", instance);
    let output = run(&[
        "plan",
        "--instance",
        path.to_str().unwrap(),
        "--strategy",
        "exact",
    ]);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let plan: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert!(
        (plan["total_aoi"].as_f64().unwrap() - 11994.20).abs() < 0.05,
        "{plan}"
    );
    assert_eq!(plan["departure"]["x"], 1500.0);
    assert_eq!(plan["start"]["x"], 0.0);
    let order: Vec<u64> = plan["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["cluster_id"].as_u64().unwrap())
        .collect();
    assert_eq!(order, vec![0, 1, 2]);
    // gen draws missions in progress reproducibly.
    let drawn = |seed: &str| {
        run(&[
            "gen",
            "--clusters",
            "5",
            "--seed",
            seed,
            "--mid-mission-packets",
            "200",
        ])
        .stdout
    };
    assert_eq!(drawn("4"), drawn("4"));
    let state: serde_json::Value = serde_json::from_slice(&drawn("4")).unwrap();
    assert!(state["uav"]["packets_on_board"].as_u64().unwrap() <= 200);
}

#[test]
fn bad_parameter_files_are_rejected_with_a_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let instance = generate(dir.path(), 3, 1);
    for (name, body, expected) in [
        ("unknown.yaml", "    spede_mps: 3.0\n", "spede_mps"),
        ("type.yaml", "    height_m: high\n", "height_m"),
        ("speed.yaml", "    speed_mps: -1.0\n", "speed_mps"),
        ("bandwidth.yaml", "    bandwidth_hz: 0.0\n", "bandwidth_hz"),
        ("strategy.yaml", "    strategy: quantum\n", "strategy"),
        (
            "time_limit.yaml",
            "    ls_time_limit_s: 1.0e20\n",
            "ls_time_limit_s",
        ),
        (
            "width.yaml",
            "    sampling_width: 4000000000\n",
            "sampling_width",
        ),
    ] {
        let path = write(
            dir.path(),
            name,
            &format!("uav_aoi_planner:\n  ros__parameters:\n{body}"),
        );
        let output = run(&[
            "plan",
            "--instance",
            instance.to_str().unwrap(),
            "--params-file",
            path.to_str().unwrap(),
        ]);
        let stderr = stderr_of(&output);
        assert_eq!(output.status.code(), Some(1), "{name}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(expected), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"));
    }
}

#[test]
fn unknown_strategy_and_missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let instance = generate(dir.path(), 3, 1);
    let output = run(&[
        "plan",
        "--instance",
        instance.to_str().unwrap(),
        "--strategy",
        "magic",
    ]);
    assert_eq!(output.status.code(), Some(2));
    let stderr = stderr_of(&output);
    assert!(
        stderr.contains("magic") && stderr.contains("exact, ls, ils, ga, sa"),
        "{stderr}"
    );

    let missing = dir.path().join("nowhere.json");
    let output = run(&["plan", "--instance", missing.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(1));
    let stderr = stderr_of(&output);
    assert!(
        stderr.contains("nowhere.json") && stderr.contains("cannot read"),
        "{stderr}"
    );
}

#[test]
fn exact_refuses_large_instances_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let instance = generate(dir.path(), 20, 1);
    let output = run(&[
        "plan",
        "--instance",
        instance.to_str().unwrap(),
        "--strategy",
        "exact",
    ]);
    assert_eq!(output.status.code(), Some(1));
    let stderr = stderr_of(&output);
    assert!(
        stderr.contains("M = 20") && stderr.contains("exact_max_clusters"),
        "{stderr}"
    );
}

#[test]
fn help_explains_the_commands() {
    let output = run(&["--help"]);
    let help = String::from_utf8_lossy(&output.stdout);
    for word in ["gen", "plan", "bench"] {
        assert!(help.contains(word), "{help}");
    }
    let plan_help = String::from_utf8_lossy(&run(&["plan", "--help"]).stdout).into_owned();
    assert!(plan_help.contains("--strategy") && plan_help.contains("infeasible"));
}

#[test]
fn the_shipped_transformer_plans_reproducibly_and_width_is_checked() {
    let dir = tempfile::tempdir().unwrap();
    let instance = generate(dir.path(), 12, 5);
    let plan_with = |strategy: &str, width: &str, seed: &str| -> Plan {
        let output = run(&[
            "plan",
            "--instance",
            instance.to_str().unwrap(),
            "--strategy",
            strategy,
            "--width",
            width,
            "--seed",
            seed,
        ]);
        assert!(output.status.success(), "{}", stderr_of(&output));
        serde_json::from_slice(&output.stdout).unwrap()
    };
    let first = plan_with("sampling", "64", "1");
    let again = plan_with("sampling", "64", "1");
    assert_eq!(first.waypoints, again.waypoints, "same seed, same plan");
    let other_seed = plan_with("sampling", "64", "2");
    assert_eq!(other_seed.strategy, "sampling");
    let output = run(&[
        "plan",
        "--instance",
        instance.to_str().unwrap(),
        "--strategy",
        "beam",
        "--width",
        "0",
    ]);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stderr_of(&output).contains("beam_width"),
        "{}",
        stderr_of(&output)
    );
}

#[test]
fn a_missing_or_broken_model_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let instance = generate(dir.path(), 6, 1);
    let plan_with_model = |model: &Path| {
        run(&[
            "plan",
            "--instance",
            instance.to_str().unwrap(),
            "--strategy",
            "greedy",
            "--model",
            model.to_str().unwrap(),
        ])
    };
    let output = plan_with_model(&dir.path().join("no_model"));
    assert_eq!(output.status.code(), Some(1));
    let stderr = stderr_of(&output);
    assert!(
        stderr.contains("model_path") && stderr.contains("no_model"),
        "{stderr}"
    );

    let broken = dir.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    write(&broken, "policy.json", "{\"d_model\": 64}");
    let output = plan_with_model(&broken);
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stderr_of(&output).contains("broken/policy.json"),
        "{}",
        stderr_of(&output)
    );

    // A transformer handed to the pointer strategies is refused by name.
    let transformer = dir.path().join("transformer");
    std::fs::create_dir(&transformer).unwrap();
    for file in ["policy.json", "policy.bpk"] {
        std::fs::copy(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("models/twa")
                .join(file),
            transformer.join(file),
        )
        .unwrap();
    }
    let output = run(&[
        "plan",
        "--instance",
        instance.to_str().unwrap(),
        "--strategy",
        "ptr-greedy",
        "--pointer-model",
        transformer.to_str().unwrap(),
    ]);
    assert_eq!(output.status.code(), Some(1));
    let stderr = stderr_of(&output);
    assert!(
        stderr.contains("transformer/policy.json") && stderr.contains("not a pointer network"),
        "{stderr}"
    );
}

/// Trains a tiny network of `architecture` through the CLI (with an interrupted and resumed
/// run), then plans with it by `strategy`, passing its folder as `model_flag`.
fn train_then_plan(architecture: &[&str], strategy: &str, model_flag: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let mut args = tiny_training(out.to_str().unwrap(), "2");
    args.extend(architecture);
    let output = run(&args);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let csv = std::fs::read_to_string(out.join("validation.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(String::from_utf8_lossy(&output.stdout).contains("epoch 1 done"));

    let again = run(&["train", "--out", out.to_str().unwrap(), "--epochs", "3"]);
    assert_eq!(again.status.code(), Some(1));
    assert!(
        stderr_of(&again).contains("--resume"),
        "{}",
        stderr_of(&again)
    );
    let resumed = run(&[
        "train",
        "--out",
        out.to_str().unwrap(),
        "--epochs",
        "3",
        "--learning-rate",
        "0.0001",
        "--resume",
    ]);
    assert!(resumed.status.success(), "{}", stderr_of(&resumed));
    let csv = std::fs::read_to_string(out.join("validation.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    let recorded: serde_json::Value = read_json(&out.join("training.json"));
    assert_eq!(recorded["learning_rate"], 0.0001);
    assert_eq!(recorded["epochs"], 3);
    assert_eq!(
        recorded["clusters"],
        serde_json::json!([5]),
        "kept when not given"
    );
    // --resume without --epochs keeps the run's count (it used to reset it to 100).
    let finished = run(&["train", "--out", out.to_str().unwrap(), "--resume"]);
    assert!(finished.status.success(), "{}", stderr_of(&finished));
    let recorded: serde_json::Value = read_json(&out.join("training.json"));
    assert_eq!(recorded["epochs"], 3);
    let csv = std::fs::read_to_string(out.join("validation.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "no epoch beyond the third: {csv}");
    // A curriculum stage: larger instances and another validation set.
    let stage = run(&[
        "train",
        "--out",
        out.to_str().unwrap(),
        "--resume",
        "--epochs",
        "4",
        "--clusters",
        "6,7",
        "--validation-clusters",
        "6",
    ]);
    assert!(stage.status.success(), "{}", stderr_of(&stage));
    let recorded: serde_json::Value = read_json(&out.join("training.json"));
    assert_eq!(recorded["clusters"], serde_json::json!([6, 7]));
    assert_eq!(recorded["validation_clusters"], 6);
    let csv = std::fs::read_to_string(out.join("validation.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    for minutes in [
        "--max-minutes=-1",
        "--max-minutes=1e300",
        "--max-minutes=NaN",
    ] {
        let refused = run(&["train", "--out", out.to_str().unwrap(), "--resume", minutes]);
        assert_eq!(refused.status.code(), Some(1), "{}", stderr_of(&refused));
        assert!(
            stderr_of(&refused).contains("--max-minutes"),
            "{}",
            stderr_of(&refused)
        );
        assert!(!stderr_of(&refused).contains("panicked"));
    }

    plans_validly(dir.path(), strategy, model_flag, &out.join("model"));
}

/// `train` into `out` for `epochs` epochs of a few steps on 5 clusters (no architecture given).
fn tiny_training<'a>(out: &'a str, epochs: &'a str) -> Vec<&'a str> {
    vec![
        "train",
        "--out",
        out,
        "--clusters",
        "5",
        "--epochs",
        epochs,
        "--steps-per-epoch",
        "3",
        "--batch",
        "8",
        "--rollouts",
        "2",
        "--validation-instances",
        "16",
        "--validation-clusters",
        "5",
    ]
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> T {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `plan` with the model in `model` (passed as `model_flag`) gives a valid plan by `strategy`.
fn plans_validly(dir: &Path, strategy: &str, model_flag: &str, model: &Path) {
    let instance = generate(dir, 7, 2);
    let output = run(&[
        "plan",
        "--instance",
        instance.to_str().unwrap(),
        "--strategy",
        strategy,
        "--width",
        "32",
        model_flag,
        model.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let plan: Plan = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(plan.strategy, strategy);
    plan.check_against(
        &Instance::from_json_file(&instance).unwrap(),
        &Params::default(),
    )
    .unwrap();
}

/// A transformer small enough to train in a test.
const TINY_TRANSFORMER: [&str; 8] = [
    "--d-model",
    "16",
    "--heads",
    "2",
    "--encoder-layers",
    "1",
    "--feed-forward",
    "32",
];

/// A transformer's run resumed with local decoding: the same weights, a stage whose best
/// model is chosen afresh and saved with the new decoding, which `plan` then uses.
#[test]
fn a_transformer_run_resumes_with_local_decoding() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let out_arg = out.to_str().unwrap();
    let mut tiny = tiny_training(out_arg, "1");
    tiny.extend(TINY_TRANSFORMER);
    let output = run(&tiny);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let refused = run(&[
        "train",
        "--out",
        out_arg,
        "--resume",
        "--neighbourhood",
        "0",
    ]);
    assert_eq!(refused.status.code(), Some(1), "{}", stderr_of(&refused));
    assert!(stderr_of(&refused).contains("`policy.neighbourhood`"));
    let local = [
        "train",
        "--out",
        out_arg,
        "--resume",
        "--epochs",
        "2",
        "--neighbourhood",
        "3",
        "--decoder-window",
        "2",
    ];
    let output = run(&local);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let recorded: serde_json::Value = read_json(&out.join("training.json"));
    assert_eq!(recorded["policy"]["Transformer"]["neighbourhood"], 3);
    assert_eq!(recorded["policy"]["Transformer"]["decoder_window"], 2);
    // The stage's first epoch is the best of the stage, whatever it scored before.
    let saved: serde_json::Value = read_json(&out.join("model/policy.json"));
    assert_eq!(saved["neighbourhood"], 3, "{saved}");
    plans_validly(dir.path(), "greedy", "--model", &out.join("model"));
}

#[test]
fn train_writes_a_transformer_that_plan_loads() {
    train_then_plan(&TINY_TRANSFORMER, "sampling", "--model");
}

#[test]
fn train_writes_a_pointer_network_that_plan_loads() {
    let pointer = ["--architecture", "pointer", "--hidden", "16"];
    train_then_plan(&pointer, "ptr-sampling", "--pointer-model");
}

#[test]
fn evaluate_quick_writes_every_result_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper");
    let params = write(
        dir.path(),
        "params.yaml",
        "uav_aoi_planner:\n  ros__parameters:\n    ga_iterations: 200\n    sampling_width: 64\n    ls_time_limit_s: 0.2\n",
    );
    let evaluate = || {
        run(&[
            "evaluate",
            "--quick",
            "--instances",
            "2",
            "--out",
            out.to_str().unwrap(),
            "--params-file",
            params.to_str().unwrap(),
        ])
    };
    let output = evaluate();
    assert!(output.status.success(), "{}", stderr_of(&output));
    let csvs = [
        "main",
        "small",
        "snr_10db",
        "snr_30db",
        "nodes_5",
        "nodes_30",
        "scale",
        "scale_reference",
    ];
    for name in csvs {
        let rows = bench_rows(&out.join(format!("{name}.csv")));
        assert!(!rows.is_empty(), "{name}.csv is empty");
        assert!(rows.iter().all(|r| r
            .hover_time_s
            .is_some_and(|h| h > 0.0 && h < r.oldest_aoi_s)));
    }
    let figures = [
        "fig5a_total_aoi",
        "fig5a_total_aoi_relative",
        "fig5b_oldest_aoi",
        "fig5b_oldest_aoi_relative",
        "fig6_energy_vs_sampling",
        "fig7a_snr_total_aoi",
        "fig7b_snr_hover_share",
        "fig8_cluster_size",
        "fig8_cluster_size_relative",
        "fig9_fleet_gain",
        "fig10_scale_relative_aoi",
        "fig10b_scale_time",
    ];
    for stem in figures {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("<text"), "{stem}.svg");
        let png = std::fs::read(out.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{stem}.png");
    }
    let tables = std::fs::read_to_string(out.join("tables.md")).unwrap();
    for heading in [
        "Fig. 5a",
        "Fig. 5b",
        "Fig. 6",
        "Table II",
        "Gap to the optimum",
        "Fig. 7",
        "Fig. 8",
        "Fig. 9",
        "Fig. 10",
    ] {
        assert!(tables.contains(heading), "tables.md lacks {heading}");
    }
    let fleet = std::fs::read_to_string(out.join("fleet.csv")).unwrap();
    assert_eq!(
        fleet.lines().count(),
        1 + 2 * 3,
        "K = 1, 2 x search, sweep, exact: {fleet}"
    );
    // The scale experiment: every strategy on every quick size, once (one instance each).
    let scale = bench_rows(&out.join("scale.csv"));
    assert_eq!(scale.len(), 2 * 7, "M = 8, 10 x 7 strategies");
    assert!(tables.contains("| 10 | reconstruct | 1 |"), "{tables}");
    // Exact runs on every quick size, so the gap table has a row per size with exact at 0.
    assert!(tables.contains("| 4 | 0.000 / 0.000 |"), "{tables}");

    // A second run resumes: nothing is planned again and the CSVs do not grow.
    let before = std::fs::read_to_string(out.join("main.csv")).unwrap();
    let output = evaluate();
    assert!(output.status.success(), "{}", stderr_of(&output));
    assert_eq!(
        std::fs::read_to_string(out.join("main.csv")).unwrap(),
        before
    );

    // --plots-only redraws from the CSVs, also for a folder where some experiments are missing.
    std::fs::remove_file(out.join("fig5a_total_aoi.png")).unwrap();
    std::fs::remove_file(out.join("nodes_30.csv")).unwrap();
    let output = run(&[
        "evaluate",
        "--quick",
        "--plots-only",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(output.status.success(), "{}", stderr_of(&output));
    assert!(out.join("fig5a_total_aoi.png").is_file());
    assert!(
        !out.join("nodes_30.csv").exists(),
        "--plots-only plans nothing"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("main.csv")).unwrap(),
        before
    );
}

#[test]
fn an_outside_solver_gets_the_candidates_and_its_tour_is_scored_by_the_planner() {
    let dir = tempfile::tempdir().unwrap();
    let instance_path = generate(dir.path(), 7, 3);
    let output = run(&["candidates", "--instance", instance_path.to_str().unwrap()]);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let candidates: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let clusters = candidates["clusters"].as_array().unwrap();
    assert_eq!(clusters.len(), 7);
    let instance = Instance::from_json_file(&instance_path).unwrap();
    let problem = uav_aoi_planner::model::Problem::new(&instance, &Params::default()).unwrap();
    for (m, cluster) in clusters.iter().enumerate() {
        let points = cluster["candidates"].as_array().unwrap();
        assert_eq!(points.len(), problem.candidates_per_cluster);
        for point in points {
            let p = point["index"].as_u64().unwrap() as usize;
            assert_eq!(problem.cluster_of(p), m);
            assert_eq!(
                point["hover_s"].as_f64().unwrap(),
                problem.candidate_hover_s[p]
            );
        }
    }
    // Every cluster's last candidate, clusters backwards: scored as the library evaluates it.
    let tour: Vec<usize> = clusters
        .iter()
        .rev()
        .map(|c| {
            c["candidates"].as_array().unwrap().last().unwrap()["index"]
                .as_u64()
                .unwrap() as usize
        })
        .collect();
    let score = |points: &[usize]| {
        let tour_path = write(
            dir.path(),
            "tour.json",
            &serde_json::json!({ "points": points }).to_string(),
        );
        run(&[
            "score",
            "--instance",
            instance_path.to_str().unwrap(),
            "--tour",
            tour_path.to_str().unwrap(),
        ])
    };
    let output = score(&tour);
    assert!(output.status.success(), "{}", stderr_of(&output));
    let scored: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(
        scored["total_aoi_s"].as_f64().unwrap(),
        uav_aoi_planner::evaluation::total_aoi_of_points_s(&problem, &tour)
    );
    let twice = [&tour[..], &tour[..1]].concat();
    let refused = score(&twice);
    assert!(!refused.status.success());
    assert!(
        stderr_of(&refused).contains("is visited twice"),
        "{}",
        stderr_of(&refused)
    );
    let refused = score(&tour[1..]);
    assert!(
        stderr_of(&refused).contains("is not visited"),
        "{}",
        stderr_of(&refused)
    );
    let refused = score(&[problem.candidate_count()]);
    assert!(
        stderr_of(&refused).contains("is not a candidate"),
        "{}",
        stderr_of(&refused)
    );
}

/// A row of a `bench` CSV, the columns these tests read.
#[derive(serde::Deserialize)]
struct BenchRow {
    oldest_aoi_s: f64,
    hover_time_s: Option<f64>,
}

fn bench_rows(path: &Path) -> Vec<BenchRow> {
    let mut csv = csv::Reader::from_path(path).unwrap();
    csv.deserialize().map(|row| row.unwrap()).collect()
}
