use nalgebra::Point2;

use super::*;
use crate::evaluation::tests::worked_example;
use crate::evaluation::Tour;
use crate::model::Problem;
use crate::params::{ModelParams, NodeParams, PlannerParams};
use crate::progress::Progress;
use crate::solvers::{SolveContext, SolveError, Solver};

fn plan_with(params: Params, instance: &Instance) -> Plan {
    Planner::new(params)
        .unwrap()
        .plan(instance, &Progress::hidden())
        .unwrap()
        .into_single()
        .unwrap()
}

/// Anytime plans need a strategy that searches in iterations: `reconstruct`.
#[cfg(feature = "learned")]
mod anytime {
    use std::ops::ControlFlow;

    use super::*;
    use crate::instance::{InstanceDistribution, UavState};

    /// `plan_anytime`'s improving plans, stopped after `stop_after` of them, and its plan.
    fn anytime_plans(params: &Params, instance: &Instance, stop_after: usize) -> (Vec<Plan>, Plan) {
        let mut improving = Vec::new();
        let mut keep = |plan: Option<Plan>| {
            improving.extend(plan);
            match improving.len() >= stop_after {
                true => ControlFlow::Break(()),
                false => ControlFlow::Continue(()),
            }
        };
        let planner = Planner::new(params.clone()).unwrap();
        let last = planner
            .plan_anytime(instance, &Progress::hidden(), &mut keep)
            .unwrap()
            .into_single()
            .unwrap();
        (improving, last)
    }

    /// A plan as its figures and waypoints say, without the time it took.
    fn untimed(plan: &Plan) -> Plan {
        Plan {
            planning_time: 0.0,
            ..plan.clone()
        }
    }

    #[test]
    fn anytime_plans_improve_and_end_in_the_plan_of_plan() {
        // M = 60: two searches side by side; M = 150: one.
        for (clusters, seed) in [(60, 5), (150, 6)] {
            let instance = InstanceDistribution::default().generate(clusters, seed);
            let params = Params {
                planner: PlannerParams {
                    rc_replans: 120,
                    ..PlannerParams::default()
                },
                ..Params::default()
            };
            let (improving, last) = anytime_plans(&params, &instance, usize::MAX);
            let plain = plan_with(params.clone(), &instance);
            assert_eq!(untimed(&last), untimed(&plain), "M = {clusters}");
            assert!(improving.len() >= 2, "M = {clusters}: {}", improving.len());
            assert!(improving.len() <= 1 + params.planner.anytime_checkpoints as usize);
            let figures: Vec<f64> = improving.iter().map(|p| p.total_aoi).collect();
            assert!(
                figures.windows(2).all(|w| w[1] < w[0]),
                "M = {clusters}: {figures:?}"
            );
            assert!(last.total_aoi <= figures[figures.len() - 1]);
            for plan in &improving {
                plan.check_against(&instance, &params).unwrap();
                assert_eq!(plan.status, PlanStatus::Ok);
            }
            // The same sequence again, and with another thread count.
            for threads in [1, 2] {
                let params = Params {
                    planner: PlannerParams {
                        planning_threads: threads,
                        ..params.planner.clone()
                    },
                    ..params.clone()
                };
                let (again, again_last) = anytime_plans(&params, &instance, usize::MAX);
                let same = |a: &[Plan], b: &[Plan]| {
                    a.iter().map(untimed).collect::<Vec<_>>()
                        == b.iter().map(untimed).collect::<Vec<_>>()
                };
                assert!(
                    same(&again, &improving),
                    "M = {clusters}, {threads} threads"
                );
                assert_eq!(untimed(&again_last), untimed(&last));
            }
            // Stopped after the first plan: nothing more is handed out.
            let (stopped, _) = anytime_plans(&params, &instance, 1);
            assert_eq!(stopped.len(), 1);
            assert_eq!(untimed(&stopped[0]), untimed(&improving[0]));
        }
    }

    #[test]
    fn anytime_plans_under_an_energy_budget_fit_it() {
        let mut instance = InstanceDistribution::default().generate(60, 8);
        let (unbudgeted, _) = anytime_plans(&Params::default(), &instance, usize::MAX);
        // Between the least and the most energy of an improving plan: some do not fit, and
        // are not handed out.
        let energies = unbudgeted.iter().map(|p| p.energy);
        let least_j = energies.clone().fold(f64::INFINITY, f64::min);
        let most_j = energies.fold(0.0, f64::max);
        assert!(least_j < most_j, "{least_j} {most_j}");
        let budget_j = 0.5 * (least_j + most_j);
        instance.uav = Some(UavState {
            energy_budget_j: Some(budget_j),
            ..UavState::empty_at(instance.start)
        });
        let (improving, last) = anytime_plans(&Params::default(), &instance, usize::MAX);
        assert!(improving.len() < unbudgeted.len());
        for plan in &improving {
            assert!(plan.energy <= budget_j, "{} > {budget_j}", plan.energy);
            assert_eq!(plan.status, PlanStatus::Ok);
        }
        assert!(last.energy <= budget_j);
        assert_eq!(
            untimed(&last),
            untimed(&plan_with(Params::default(), &instance))
        );
    }
}

#[test]
fn plans_survive_json_and_check_out() {
    for strategy in [
        Strategy::Exact,
        Strategy::LocalSearch,
        Strategy::Genetic,
        Strategy::SimulatedAnnealing,
    ] {
        let params = Params {
            planner: PlannerParams {
                strategy,
                ga_iterations: 100,
                ..PlannerParams::default()
            },
            ..Params::default()
        };
        let plan = plan_with(params.clone(), &worked_example());
        assert_eq!(plan.status, PlanStatus::Ok);
        let parsed: Plan = serde_json::from_str(&serde_json::to_string(&plan).unwrap()).unwrap();
        parsed.check_against(&worked_example(), &params).unwrap();
    }
}

#[test]
fn tampered_plans_fail_the_check() {
    let params = Params {
        planner: PlannerParams {
            strategy: Strategy::Exact,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    let plan = plan_with(params.clone(), &worked_example());
    let mut cheaper = plan.clone();
    cheaper.total_aoi -= 1.0;
    assert!(cheaper.check_against(&worked_example(), &params).is_err());
    let mut outside = plan.clone();
    outside.waypoints[0].x += 500.0;
    assert!(outside.check_against(&worked_example(), &params).is_err());
    let mut twice = plan;
    twice.waypoints[1].cluster_id = twice.waypoints[0].cluster_id;
    assert!(twice.check_against(&worked_example(), &params).is_err());
}

struct PanickingSolver;

impl Solver for PanickingSolver {
    fn strategy(&self) -> Strategy {
        Strategy::LocalSearch
    }
    fn solve(&self, _: &Problem, _: &mut SolveContext) -> Result<Tour, SolveError> {
        panic!("index out of bounds: the len is 3 but the index is 7")
    }
}

#[test]
fn a_panicking_solver_gives_a_failed_plan() {
    let planner = Planner::new(Params::default())
        .unwrap()
        .with_solver(Box::new(PanickingSolver));
    let plan = planner.plan_or_failure(&worked_example(), &Progress::hidden(), None);
    assert_eq!(plan.status, PlanStatus::Failed);
    assert!(plan.plans[0].plan.waypoints.is_empty());
    let reason = plan.reason.unwrap();
    assert!(reason.contains("panicked: index out of bounds"), "{reason}");
}

#[test]
fn plan_reusing_keeps_the_planner_and_turns_errors_into_failed_plans() {
    let mut cached = None;
    let exact = Params {
        planner: PlannerParams {
            strategy: Strategy::Exact,
            exact_max_clusters: 2,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    let plan = plan_reusing(
        &mut cached,
        &exact,
        &worked_example(),
        &Progress::hidden(),
        None,
    );
    assert_eq!(plan.status, PlanStatus::Failed);
    assert!(plan.reason.unwrap().contains("exact_max_clusters"));
    assert!(cached.is_some(), "the planner is kept for the next job");
    let roomy = Params {
        planner: PlannerParams {
            exact_max_clusters: 13,
            ..exact.planner
        },
        ..exact
    };
    let plan = plan_reusing(
        &mut cached,
        &roomy,
        &worked_example(),
        &Progress::hidden(),
        None,
    );
    assert_eq!(plan.status, PlanStatus::Ok);
    assert_eq!(cached.as_ref().unwrap().params(), &roomy);
}

#[test]
fn a_node_only_parameter_keeps_the_planner_and_a_planning_one_rebuilds_it() {
    static BUILDS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    fn counted(params: Params) -> Result<Planner, PlanError> {
        BUILDS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        Planner::new(params)
    }
    let builds = || BUILDS.load(std::sync::atomic::Ordering::SeqCst);
    let base = Params {
        planner: PlannerParams {
            strategy: Strategy::SimulatedAnnealing,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    let node_only = Params {
        node: NodeParams {
            start_x_m: 100.0,
            frame_id: "odom".into(),
            datum_latitude_deg: Some(47.0),
            datum_longitude_deg: Some(8.0),
            datum_altitude_m: Some(400.0),
            replan_debounce_ms: 5_000,
            replan_period_s: 3.0,
            log_dir: "elsewhere".into(),
            state_position_period_s: 0.0,
            fleet: vec!["uav_1".into(), "uav_2".into()],
            fleet_state_timeout_s: 3.0,
            battery_capacity_j: 1.0e5,
            ..base.node.clone()
        },
        ..base.clone()
    };
    let planner = kept_or_built(None, &base, counted).unwrap();
    let first = planner
        .plan(&worked_example(), &Progress::hidden())
        .unwrap();
    let planner = kept_or_built(Some(planner), &node_only, counted).unwrap();
    assert_eq!(builds(), 1, "a node-only change builds nothing");
    assert_eq!(
        planner.params(),
        &node_only,
        "and the planner holds the new set"
    );
    let fresh = Planner::new(node_only.clone()).unwrap();
    let again = fresh.plan(&worked_example(), &Progress::hidden()).unwrap();
    assert_eq!(
        (&first.plans[0].plan.waypoints, first.total_aoi),
        (&again.plans[0].plan.waypoints, again.total_aoi),
        "node-only parameters do not change a plan"
    );
    let reseeded = Params {
        planner: PlannerParams {
            seed: 7,
            ..node_only.planner
        },
        ..node_only
    };
    let planner = kept_or_built(Some(planner), &reseeded, counted).unwrap();
    assert_eq!(builds(), 2, "a planning parameter builds a new planner");
    assert_eq!(planner.params(), &reseeded);
}

#[test]
fn instances_outside_the_map_are_refused() {
    let mut far = worked_example();
    far.clusters[0].x = 2.0e6;
    let err = Planner::new(Params::default())
        .unwrap()
        .plan(&far, &Progress::hidden())
        .unwrap_err();
    assert!(err.to_string().contains("clusters[0].x"), "{err}");
}

#[test]
fn in_flight_plans_check_out_and_go_home_when_nothing_is_left() {
    let params = Params::default();
    let mut instance = crate::evaluation::tests::worked_example_in_flight();
    let plan = plan_with(params.clone(), &instance);
    assert_eq!(plan.status, PlanStatus::Ok);
    assert!(
        (plan.total_aoi - 11994.2246).abs() < 1e-3,
        "{}",
        plan.total_aoi
    );
    let departure = plan.departure.unwrap();
    assert_eq!(
        (departure.x, departure.y, departure.z),
        (1500.0, 500.0, 100.0)
    );
    let json = serde_json::to_string(&plan).unwrap();
    let parsed: Plan = serde_json::from_str(&json).unwrap();
    parsed.check_against(&instance, &params).unwrap();
    // The same plan read as one from the base is refused.
    let mut from_base = parsed.clone();
    from_base.departure = None;
    assert!(from_base.check_against(&instance, &params).is_err());
    // The first arrival counts from the state's time, not from take-off.
    let first_leg_m = (Point2::new(departure.x, departure.y)
        - Point2::new(plan.waypoints[0].x, plan.waypoints[0].y))
    .norm();
    assert!((plan.waypoints[0].time_from_start - first_leg_m / 15.0).abs() < 1e-9);

    instance.clusters.clear();
    let home = plan_with(params, &instance);
    assert_eq!(home.status, PlanStatus::NoClusters);
    let home_s = (1500.0f64.powi(2) + 500.0f64.powi(2)).sqrt() / 15.0;
    assert!((home.mission_time - home_s).abs() < 1e-9);
    assert!((home.total_aoi - (3000.0 + 15.0 * home_s)).abs() < 1e-9);
}

#[test]
fn a_plan_before_take_off_has_no_departure() {
    let plan = plan_with(Params::default(), &worked_example());
    assert_eq!(plan.departure, None);
    assert!(!serde_json::to_string(&plan).unwrap().contains("departure"));
}

#[test]
fn empty_and_infeasible_instances() {
    let empty = Instance {
        datum: None,
        start: crate::instance::PlanarPoint { x: 1.0, y: 2.0 },
        clusters: Vec::new(),
        uav: None,
        uavs: None,
    };
    let plan = plan_with(Params::default(), &empty);
    assert_eq!(plan.status, PlanStatus::NoClusters);
    assert_eq!(
        plan.start,
        Position {
            x: 1.0,
            y: 2.0,
            z: 100.0,
            geographic: None,
        }
    );
    let params = Params {
        model: ModelParams {
            snr_threshold_db: 60.0,
            ..ModelParams::default()
        },
        ..Params::default()
    };
    let plan = plan_with(params, &worked_example());
    assert_eq!(plan.status, PlanStatus::Infeasible);
    assert!(plan.waypoints.is_empty());
    assert!(plan.reason.unwrap().contains("snr_threshold_db"));
}

#[test]
fn an_observer_hears_the_search_s_phase_steps_and_end() {
    use std::sync::atomic::{AtomicU64, Ordering};
    #[derive(Default)]
    struct Counting {
        total: AtomicU64,
        last_position: AtomicU64,
        finished: AtomicU64,
    }
    impl crate::progress::Observer for Counting {
        fn reset(&self, _label: &str, total: u64) {
            self.total.store(total, Ordering::SeqCst);
        }
        fn set_position(&self, position: u64) {
            self.last_position.store(position, Ordering::SeqCst);
        }
        fn finish(&self) {
            self.finished.fetch_add(1, Ordering::SeqCst);
        }
    }
    let params = Params {
        planner: PlannerParams {
            strategy: Strategy::Genetic,
            ga_iterations: 200,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    let heard = Counting::default();
    let plan = Planner::new(params)
        .unwrap()
        .plan(&worked_example(), &heard)
        .unwrap();
    assert_eq!(plan.status, PlanStatus::Ok);
    assert_eq!(
        heard.total.load(Ordering::SeqCst),
        200,
        "one step per generation"
    );
    // The GA says where it is every 64 generations.
    assert_eq!(heard.last_position.load(Ordering::SeqCst), 192);
    assert_eq!(heard.finished.load(Ordering::SeqCst), 1);
}
