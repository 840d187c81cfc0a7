//! Hostile input: arbitrary bytes and field values as cluster reports, arbitrary JSON instances
//! and arbitrary parameter files. Nothing may panic; what is refused gets an error that names
//! what is wrong; what is accepted plans to a finite result with every strategy.

use std::path::Path;
use std::sync::OnceLock;

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use uav_aoi_planner::instance::{Cluster, Instance, PlanarPoint};
use uav_aoi_planner::interfaces::cluster_set::ClusterSet;
use uav_aoi_planner::interfaces::messages::{ClusterReport, Header, Point};
use uav_aoi_planner::limits;
use uav_aoi_planner::params::{ModelParams, PlannerParams};
use uav_aoi_planner::plan::{Plan, PlanStatus, Planner};
use uav_aoi_planner::progress::Progress;
use uav_aoi_planner::{Params, Strategy as PlanningStrategy};

/// Fixed seed: CI explores the same cases on every machine; a case that hangs fails.
/// `PROPTEST_EXPLORE=N` runs N cases from a random seed instead, to search for new ones.
fn config() -> ProptestConfig {
    let explore = std::env::var("PROPTEST_EXPLORE")
        .ok()
        .and_then(|n| n.parse().ok());
    ProptestConfig {
        cases: explore.unwrap_or(64),
        rng_seed: match explore {
            Some(_) => RngSeed::Random,
            None => RngSeed::Fixed(2026),
        },
        failure_persistence: None,
        timeout: 60_000,
        ..ProptestConfig::default()
    }
}

/// Every strategy, each with knobs small enough for property tests.
fn planners() -> &'static Vec<Planner> {
    static PLANNERS: OnceLock<Vec<Planner>> = OnceLock::new();
    PLANNERS.get_or_init(|| {
        let learned: &[&str] = if cfg!(feature = "learned") {
            &["greedy", "beam", "ptr-greedy"]
        } else {
            &[]
        };
        ["exact", "ls", "ga", "sa"]
            .iter()
            .chain(learned)
            .map(|strategy| {
                Planner::new(Params {
                    planner: PlannerParams {
                        strategy: strategy.parse().unwrap(),
                        ls_time_limit_s: 0.05,
                        ga_iterations: 20,
                        beam_width: 4,
                        ..PlannerParams::default()
                    },
                    ..Params::default()
                })
                .unwrap()
            })
            .collect()
    })
}

/// A plan is either refused with a status and a reason, or passes the planner's own check
/// against its instance with every number in it finite.
fn assert_sane(plan: &Plan, instance: &Instance, params: &Params) {
    match plan.status {
        PlanStatus::Ok | PlanStatus::Partial | PlanStatus::NoClusters => {
            plan.check_against(instance, params)
                .unwrap_or_else(|e| panic!("{e}: {plan:?}"));
            let figures = [
                plan.total_aoi,
                plan.oldest_aoi,
                plan.mission_time,
                plan.energy,
            ];
            assert!(figures.iter().all(|v| v.is_finite()), "{plan:?}");
            for w in &plan.waypoints {
                assert!(w.time_from_start.is_finite() && w.hover_duration.is_finite());
            }
        }
        _ => assert!(plan.reason.as_ref().is_some_and(|r| !r.is_empty())),
    }
}

fn plan_with_every_strategy(instance: &Instance) {
    for planner in planners() {
        let plan = planner
            .plan_or_failure(instance, &Progress::hidden(), None)
            .into_single()
            .unwrap();
        assert_ne!(
            plan.status,
            PlanStatus::Failed,
            "{}: {:?}",
            planner.strategy().name(),
            plan.reason
        );
        assert_sane(&plan, instance, planner.params());
    }
}

/// Floats that matter: the extremes, the map's edges, and anything at all.
fn any_coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(1e200),
        1 => Just(-1e200),
        1 => Just(limits::DEFAULT_MAP_EXTENT_M),
        1 => Just(-limits::DEFAULT_MAP_EXTENT_M),
        1 => Just(limits::DEFAULT_MAP_EXTENT_M * (1.0 + 1e-12)),
        2 => -2.0e6..2.0e6,
        8 => -5000.0..5000.0,
        1 => any::<f64>(),
    ]
}

fn any_report() -> impl Strategy<Value = ClusterReport> {
    (
        0u32..8,
        any_coordinate(),
        any_coordinate(),
        prop_oneof![
            1 => Just(0u32),
            1 => Just(limits::MAX_NODE_COUNT),
            6 => 1u32..40,
            1 => any::<u32>(),
        ],
        prop_oneof![Just(0u8), Just(1u8), any::<u8>()],
        prop_oneof![Just(String::new()), Just("map".to_owned()), ".{0,8}"],
    )
        .prop_map(
            |(cluster_id, x, y, node_count, action, frame_id)| ClusterReport {
                header: Header {
                    frame_id,
                    ..Header::default()
                },
                cluster_id,
                position: Point { x, y, z: 0.0 },
                node_count,
                action,
            },
        )
}

proptest! {
    #![proptest_config(config())]

    /// Arbitrary bytes on the reports topic: decoding fails cleanly or yields a report that the
    /// cluster set validates like any other.
    #[test]
    fn arbitrary_bytes_as_a_cdr_report(bytes in proptest::collection::vec(any::<u8>(), 0..128)) {
        let decoded = cdr_encoding::from_bytes::<ClusterReport, byteorder::LittleEndian>(&bytes);
        if let Ok((report, _)) = decoded {
            let mut set = ClusterSet::new("map", 10, limits::DEFAULT_MAP_EXTENT_M);
            if let Err(e) = set.apply(&report) {
                let prefix = format!("cluster {}:", report.cluster_id);
                prop_assert!(e.to_string().starts_with(&prefix), "{}", e);
            }
        }
    }

    /// Arbitrary field values: a bad report changes nothing and says why; whatever set the
    /// accepted ones make plans finitely with every strategy.
    #[test]
    fn arbitrary_reports_never_poison_planning(reports in proptest::collection::vec(any_report(), 1..12)) {
        let mut set = ClusterSet::new("map", 6, limits::DEFAULT_MAP_EXTENT_M);
        for report in &reports {
            let before = set.clone();
            if let Err(e) = set.apply(report) {
                prop_assert_eq!(&set, &before);
                let prefix = format!("cluster {}:", report.cluster_id);
                prop_assert!(e.to_string().starts_with(&prefix), "{}", e);
            }
        }
        plan_with_every_strategy(&set.instance(PlanarPoint { x: 0.0, y: 0.0 }));
    }

    /// Arbitrary JSON, and instances with arbitrary numbers: refused with a message naming
    /// the field, or planned.
    #[test]
    fn arbitrary_json_instances(
        text in ".{0,64}",
        clusters in proptest::collection::vec(
            (any::<u32>(), any_coordinate(), any_coordinate(), any::<i64>()), 0..5),
    ) {
        let _ = Instance::from_json_str(&text);
        let listed: Vec<String> = clusters
            .iter()
            .map(|(id, x, y, n)| {
                format!(r#"{{"id": {id}, "x": {}, "y": {}, "node_count": {n}}}"#, json_number(*x), json_number(*y))
            })
            .collect();
        let text = format!(r#"{{"start": {{"x": 0, "y": 0}}, "clusters": [{}]}}"#, listed.join(", "));
        match Instance::from_json_str(&text) {
            Ok(instance) => {
                for planner in planners() {
                    let plan = planner.plan_or_failure(&instance, &Progress::hidden(), None)
            .into_single()
            .unwrap();
                    // Outside the map is refused by name; anything else plans.
                    match plan.status {
                        PlanStatus::Failed => prop_assert!(
                            plan.reason.as_deref().unwrap_or_default().contains("outside the map"),
                            "{:?}", plan.reason
                        ),
                        _ => assert_sane(&plan, &instance, planner.params()),
                    }
                }
            }
            Err(e) => prop_assert!(e.to_string().contains("clusters") || e.to_string().contains("line"), "{e}"),
        }
    }

    /// Energy budgets of any size, from anywhere: refused naming `uav.energy_budget_j`, or
    /// planned by every strategy within the budget (or said to be infeasible).
    #[test]
    fn arbitrary_energy_budgets(
        budget_j in prop_oneof![
            1 => Just(f64::NAN), 1 => Just(f64::INFINITY), 1 => Just(-1.0), 1 => Just(0.0),
            1 => Just(1e-300), 1 => Just(limits::MAX_ENERGY_BUDGET_J),
            1 => Just(limits::MAX_ENERGY_BUDGET_J * 2.0), 6 => 0.0f64..2.0e5,
        ],
        x in -3000.0f64..6000.0,
        y in -3000.0f64..6000.0,
        clusters in proptest::collection::vec((0.0f64..3000.0, 0.0f64..3000.0, 1u32..40), 0..6),
    ) {
        let instance = Instance {
            datum: None,
            start: PlanarPoint { x: 0.0, y: 0.0 },
            clusters: clusters
                .iter()
                .enumerate()
                .map(|(i, &(x, y, node_count))| Cluster { id: i as u32, x, y, node_count })
                .collect(),
            uav: Some(uav_aoi_planner::instance::UavState {
                x,
                y,
                energy_budget_j: Some(budget_j),
                ..Default::default()
            }),
            uavs: None,
        };
        let valid = (0.0..=limits::MAX_ENERGY_BUDGET_J).contains(&budget_j);
        for planner in planners() {
            let plan = planner.plan_or_failure(&instance, &Progress::hidden(), None)
            .into_single()
            .unwrap();
            if !valid {
                prop_assert_eq!(plan.status, PlanStatus::Failed);
                prop_assert!(plan.reason.as_deref().unwrap_or_default().contains("uav.energy_budget_j"));
                continue;
            }
            assert_sane(&plan, &instance, planner.params());
            match plan.status {
                PlanStatus::Ok | PlanStatus::Partial | PlanStatus::NoClusters => {
                    prop_assert!(plan.energy <= budget_j, "{}: {} J > {budget_j} J", planner.strategy(), plan.energy);
                    prop_assert_eq!(plan.waypoints.len() + plan.skipped_cluster_ids.len(), instance.clusters.len());
                }
                PlanStatus::Infeasible => {
                    prop_assert!(plan.waypoints.is_empty() && plan.energy > budget_j);
                }
                PlanStatus::Failed => prop_assert!(false, "{:?}", plan.reason),
            }
        }
    }

    /// A parameter file setting one key to an arbitrary value: accepted and usable, or refused
    /// with an error that names the key.
    #[test]
    fn arbitrary_parameter_values(key_index in 0usize..64, value in any_yaml_value()) {
        let keys: Vec<String> = Params::default().to_json_map().keys().cloned().collect();
        let key = &keys[key_index % keys.len()];
        let text = format!("uav_aoi_planner:\n  ros__parameters:\n    {key}: {value}\n");
        match Params::from_yaml_str(&text, Path::new("fuzz.yaml")) {
            Ok(params) => {
                // Usable: a planner builds (or refuses by name) and plans a small instance.
                if let Ok(planner) = Planner::new(Params {
                    planner: PlannerParams {
                        ls_time_limit_s: 0.05,
                        ga_iterations: 20,
                        ..params.planner
                    },
                    ..params
                }) {
                    let instance = small_instance();
                    let plan = planner.plan_or_failure(&instance, &Progress::hidden(), None)
            .into_single()
            .unwrap();
                    prop_assert_ne!(plan.status, PlanStatus::Failed, "{}: {:?}", key, plan.reason);
                    assert_sane(&plan, &instance, planner.params());
                }
            }
            Err(e) => prop_assert!(e.to_string().contains(key.as_str()), "{key}: {value} -> {e}"),
        }
    }

    /// Any value inside a parameter's documented range (its ends included) is accepted, and
    /// plans finitely: the ranges of `limits` are what keeps the model finite.
    #[test]
    fn every_value_in_range_plans(
        range_index in 0usize..limits::PARAMETER_RANGES.len(),
        at in prop_oneof![Just(0.0), Just(1.0), 0.0..=1.0f64],
        strategy in prop_oneof![Just("exact"), Just("ls")],
    ) {
        let (key, min, max) = limits::PARAMETER_RANGES[range_index];
        // `exact` refuses instances above its limit by design.
        let strategy = if key == "exact_max_clusters" { "ls" } else { strategy };
        let base = Params {
            planner: PlannerParams {
                strategy: strategy.parse().unwrap(),
                ls_time_limit_s: 0.05,
                ..PlannerParams::default()
            },
            ..Params::default()
        };
        let value = min + at * (max - min);
        let json = if base.to_json_map()[key].is_f64() {
            serde_json::json!(value)
        } else {
            serde_json::json!(value.round() as u64)
        };
        let params = base.with_value(key, json.clone());
        prop_assert!(params.is_ok(), "{} = {}: {:?}", key, json, params.err());
        let instance = small_instance();
        let planner = Planner::new(params.unwrap()).unwrap();
        let plan = planner.plan_or_failure(&instance, &Progress::hidden(), None)
            .into_single()
            .unwrap();
        // A map smaller than the instance refuses it by name.
        let refused_by_the_map = key == "map_extent_m"
            && plan.reason.as_deref().is_some_and(|r| r.contains("outside the map"));
        prop_assert!(plan.status != PlanStatus::Failed || refused_by_the_map, "{} = {}: {:?}", key, json, plan.reason);
        assert_sane(&plan, &instance, planner.params());
    }

    /// Every parameter at once anywhere in its range, extremes together: still finite.
    #[test]
    fn all_parameters_in_range_together_plan(
        positions in proptest::collection::vec(prop_oneof![Just(0.0), Just(1.0), 0.0..=1.0f64], limits::PARAMETER_RANGES.len()),
    ) {
        let mut params = Params::default();
        for (&(key, min, max), at) in limits::PARAMETER_RANGES.iter().zip(positions) {
            let value = min + at * (max - min);
            let json = if params.to_json_map()[key].is_f64() {
                serde_json::json!(value)
            } else {
                serde_json::json!(value.round() as u64)
            };
            if let Ok(changed) = params.with_value(key, json) {
                params = changed;
            }
        }
        let params = Params {
            model: ModelParams {
                map_extent_m: 1e6,
                ..params.model
            },
            planner: PlannerParams {
                strategy: PlanningStrategy::LocalSearch,
                ls_time_limit_s: 0.05,
                ..params.planner
            },
            ..params
        };
        let instance = small_instance();
        let planner = Planner::new(params).unwrap();
        let plan = planner.plan_or_failure(&instance, &Progress::hidden(), None)
            .into_single()
            .unwrap();
        prop_assert_ne!(plan.status, PlanStatus::Failed, "{:?}", plan.reason);
        assert_sane(&plan, &instance, planner.params());
    }

    /// Arbitrary text as a parameter file: a clear error, never a panic.
    #[test]
    fn arbitrary_parameter_files(text in "(.|\n){0,80}") {
        if let Err(e) = Params::from_yaml_str(&text, Path::new("fuzz.yaml")) {
            prop_assert!(e.to_string().starts_with("fuzz.yaml") || e.to_string().starts_with("parameter"), "{e}");
        }
    }
}

/// YAML scalars of every kind, extremes included.
fn any_yaml_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:e}")),
        any::<i64>().prop_map(|v| v.to_string()),
        Just("1.0e20".to_owned()),
        Just("-1.0e20".to_owned()),
        Just(".nan".to_owned()),
        Just(".inf".to_owned()),
        Just("0".to_owned()),
        Just("true".to_owned()),
        Just("\"humble\"".to_owned()),
        Just("[1, 2]".to_owned()),
        "[a-z]{0,6}",
    ]
}

/// JSON has no NaN or infinity: such values are written as overflowing literals.
fn json_number(value: f64) -> String {
    if value.is_finite() {
        format!("{value:e}")
    } else if value.is_sign_negative() {
        "-1e999".to_owned()
    } else {
        "1e999".to_owned()
    }
}

fn small_instance() -> Instance {
    Instance {
        datum: None,
        start: PlanarPoint { x: 0.0, y: 0.0 },
        clusters: vec![
            Cluster {
                id: 3,
                x: 1000.0,
                y: 0.0,
                node_count: 10,
            },
            Cluster {
                id: 8,
                x: 1000.0,
                y: 1000.0,
                node_count: 20,
            },
            Cluster {
                id: 5,
                x: 0.0,
                y: 1000.0,
                node_count: 30,
            },
        ],
        uav: None,
        uavs: None,
    }
}

/// The corners of the largest map, every cluster as large as a report may say: the model's
/// numbers stay finite and every strategy plans.
#[test]
fn the_extremes_the_bounds_allow_plan_with_every_strategy() {
    let edge = limits::DEFAULT_MAP_EXTENT_M;
    let corners = [
        (edge, edge),
        (-edge, edge),
        (-edge, -edge),
        (edge, -edge),
        (edge, 0.0),
    ];
    let instance = Instance {
        datum: None,
        start: PlanarPoint { x: -edge, y: -edge },
        clusters: corners
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| Cluster {
                id: i as u32,
                x,
                y,
                node_count: limits::MAX_NODE_COUNT,
            })
            .collect(),
        uav: None,
        uavs: None,
    };
    plan_with_every_strategy(&instance);

    let widest = limits::MAX_MAP_EXTENT_M;
    let params = Params {
        model: ModelParams {
            map_extent_m: widest,
            speed_mps: limits::parameter_range("speed_mps").unwrap().0,
            ..ModelParams::default()
        },
        planner: PlannerParams {
            strategy: PlanningStrategy::LocalSearch,
            ls_time_limit_s: 0.05,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    let far = Instance {
        datum: None,
        start: PlanarPoint {
            x: -widest,
            y: -widest,
        },
        clusters: vec![
            Cluster {
                id: 1,
                x: widest,
                y: widest,
                node_count: limits::MAX_NODE_COUNT,
            },
            Cluster {
                id: 2,
                x: -widest,
                y: widest,
                node_count: limits::MAX_NODE_COUNT,
            },
        ],
        uav: None,
        uavs: None,
    };
    let planner = Planner::new(params).unwrap();
    let plan = planner
        .plan(&far, &Progress::hidden())
        .unwrap()
        .into_single()
        .unwrap();
    assert_sane(&plan, &far, planner.params());
}

/// `ls_time_limit_s: 1.0e20` used to panic in `Duration::from_secs_f64`.
#[test]
fn huge_time_limits_and_widths_are_refused_by_name() {
    for (key, value) in [
        ("ls_time_limit_s", "1.0e20"),
        ("sampling_width", "4000000000"),
        ("beam_width", "100000"),
        ("map_extent_m", "1.0e300"),
        ("start_x_m", "2.0e6"),
        ("ros_distro", "\"foxy\""),
    ] {
        let text = format!("uav_aoi_planner:\n  ros__parameters:\n    {key}: {value}\n");
        let err = Params::from_yaml_str(&text, Path::new("p.yaml")).unwrap_err();
        assert!(err.to_string().contains(key), "{key}: {err}");
    }
}
