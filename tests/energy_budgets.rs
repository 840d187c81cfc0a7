//! Energy budgets (spec, *Energy budgets*): the worked examples, every strategy's plans checked
//! by an independent evaluation of their waypoints against the exact optimum, single and
//! fleet, and the budgets at the edges.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use uav_aoi_planner::instance::{FleetUav, Instance, InstanceDistribution, UavState};
use uav_aoi_planner::params::PlannerParams;
use uav_aoi_planner::plan::fleet::{Allocation, FleetPlan};
use uav_aoi_planner::plan::{Plan, PlanStatus, Planner};
use uav_aoi_planner::progress::Progress;
use uav_aoi_planner::{Params, Strategy};

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(31),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Every strategy this build has, with knobs small enough for property tests; the default
/// (`reconstruct`) with its own.
fn strategies() -> Vec<Strategy> {
    let learned: &[&str] = match cfg!(feature = "learned") {
        true => &["greedy", "sampling", "reconstruct", "ptr-greedy"],
        false => &[],
    };
    ["exact", "ls", "ga", "sa"]
        .iter()
        .chain(learned)
        .map(|s| s.parse().unwrap())
        .collect()
}

/// The heuristic path of every strategy: `budget_exact_max_clusters` 0, so that no instance is
/// handed to the exact programme (`default_params` keeps the default, 10).
fn params(strategy: Strategy) -> Params {
    Params {
        planner: PlannerParams {
            budget_exact_max_clusters: 0,
            ..(default_params(strategy)).planner
        },
        ..default_params(strategy)
    }
}

fn default_params(strategy: Strategy) -> Params {
    Params {
        planner: PlannerParams {
            strategy,
            ga_iterations: 100,
            sampling_width: 16,
            ..PlannerParams::default()
        },
        ..Params::default()
    }
}

fn plan(strategy: Strategy, instance: &Instance) -> Plan {
    Planner::new(params(strategy))
        .unwrap()
        .plan(instance, &Progress::hidden())
        .unwrap()
        .into_single()
        .unwrap()
}

/// The spec's three clusters, the UAV at the base with `budget_j`.
fn worked_example(budget_j: Option<f64>) -> Instance {
    let text = r#"{"start": {"x": 0, "y": 0}, "clusters": [
        {"id": 0, "x": 1000, "y": 0, "node_count": 10},
        {"id": 1, "x": 1000, "y": 1000, "node_count": 20},
        {"id": 2, "x": 0, "y": 1000, "node_count": 30}]}"#;
    let mut instance = Instance::from_json_str(text).unwrap();
    instance.uav = budget_j.map(|budget_j| UavState {
        energy_budget_j: Some(budget_j),
        ..UavState::empty_at(instance.start)
    });
    instance
}

fn ids(plan: &Plan) -> Vec<u32> {
    plan.waypoints.iter().map(|w| w.cluster_id).collect()
}

#[test]
fn the_spec_worked_examples_with_exact_and_the_default() {
    let unconstrained = plan(Strategy::Exact, &worked_example(None));
    assert!((unconstrained.total_aoi - 6021.54).abs() < 0.01);
    assert!((unconstrained.energy - 28117.82).abs() < 0.01);
    let mut defaults = vec![Strategy::Exact, Strategy::LocalSearch];
    if cfg!(feature = "learned") {
        defaults.push(Params::default().planner.strategy);
    }
    for strategy in defaults {
        let instance = worked_example(Some(27700.0));
        let all = plan(strategy, &instance);
        all.check_against(&instance, &params(strategy)).unwrap();
        assert_eq!(all.status, PlanStatus::Ok, "{strategy}");
        assert_eq!(ids(&all), vec![0, 1, 2], "{strategy}: the same order");
        assert!(
            (all.total_aoi - 6037.24).abs() < 0.01,
            "{strategy}: {}",
            all.total_aoi
        );
        assert!(
            (all.energy - 27403.80).abs() < 0.01,
            "{strategy}: {}",
            all.energy
        );
        assert_eq!(all.energy_budget_j, Some(27700.0));
        assert!((all.energy_margin_j.unwrap() - (27700.0 - all.energy)).abs() < 1e-9);

        let instance = worked_example(Some(25000.0));
        let partial = plan(strategy, &instance);
        partial.check_against(&instance, &params(strategy)).unwrap();
        assert_eq!(partial.status, PlanStatus::Partial, "{strategy}");
        assert_eq!(partial.skipped_cluster_ids, vec![0], "{strategy}");
        assert_eq!(partial.packets_collected(), 50.0);
        assert!(
            (partial.total_aoi - 4431.47).abs() < 0.01,
            "{strategy}: {}",
            partial.total_aoi
        );
        assert!(
            (partial.energy - 24560.17).abs() < 0.01,
            "{strategy}: {}",
            partial.energy
        );
        assert!(partial.reason.as_deref().unwrap().contains("10 packets"));
    }
}

#[test]
fn a_huge_budget_plans_what_no_budget_plans() {
    let distribution = InstanceDistribution::default();
    for strategy in strategies() {
        for instance in [
            distribution.generate(9, 4),
            distribution.generate_mid_mission(9, 200, 5),
        ] {
            let free = plan(strategy, &instance);
            let mut budgeted = instance.clone();
            let state = instance.uav.unwrap_or(UavState::empty_at(instance.start));
            budgeted.uav = Some(UavState {
                energy_budget_j: Some(1e12),
                ..state
            });
            let huge = plan(strategy, &budgeted);
            assert_eq!(huge.waypoints, free.waypoints, "{strategy}");
            assert_eq!(huge.total_aoi, free.total_aoi, "{strategy}");
            assert_eq!(huge.energy_margin_j, Some(1e12 - free.energy));
            assert_eq!(free.energy_budget_j, None);
            assert!(!serde_json::to_string(&free)
                .unwrap()
                .contains("energy_budget_j"));
        }
    }
}

#[test]
fn budgets_at_the_edges() {
    let in_flight = |budget_j: f64| {
        let mut instance = worked_example(None);
        instance.uav = Some(UavState {
            x: 1500.0,
            y: 500.0,
            packets_on_board: 15,
            age_on_board_s: 3000.0,
            oldest_age_on_board_s: 400.0,
            energy_budget_j: Some(budget_j),
        });
        instance
    };
    let way_home = plan(Strategy::LocalSearch, &in_flight(1e12));
    let home_j = {
        let no_clusters = Instance {
            clusters: Vec::new(),
            ..in_flight(1e12)
        };
        plan(Strategy::LocalSearch, &no_clusters).energy
    };
    assert!(way_home.energy > home_j);
    for strategy in [Strategy::Exact, Strategy::LocalSearch] {
        // Exactly the way home: fly it, skip everything.
        let instance = in_flight(home_j);
        let home = plan(strategy, &instance);
        assert_eq!(home.status, PlanStatus::Partial, "{strategy}");
        assert!(home.waypoints.is_empty());
        assert_eq!(home.skipped_cluster_ids, vec![0, 1, 2]);
        assert_eq!(home.energy_margin_j, Some(0.0));
        home.check_against(&instance, &params(strategy)).unwrap();
        // A joule short of it: infeasible, the way home flagged, never a plan that fits.
        let short = plan(strategy, &in_flight(home_j - 1.0));
        assert_eq!(short.status, PlanStatus::Infeasible, "{strategy}");
        assert!(short.waypoints.is_empty());
        assert_eq!(short.energy, home_j);
        assert!(short.energy_margin_j.unwrap() < 0.0);
        assert_eq!(short.skipped_cluster_ids, vec![0, 1, 2]);
        let reason = short.reason.unwrap();
        assert!(reason.contains("short of even the flight home"), "{reason}");
        // Zero: infeasible in flight; at the base it is the empty flight.
        assert_eq!(
            plan(strategy, &in_flight(0.0)).status,
            PlanStatus::Infeasible
        );
        let at_base = plan(strategy, &worked_example(Some(0.0)));
        assert_eq!(at_base.status, PlanStatus::Partial);
        assert_eq!((at_base.energy, at_base.energy_margin_j), (0.0, Some(0.0)));
    }
    // Negative, NaN (not JSON, so built in code) and beyond any battery: refused by name.
    for bad in [-1.0, f64::NAN, f64::INFINITY, 2e12] {
        let err = Planner::new(Params::default())
            .unwrap()
            .plan(&in_flight(bad), &Progress::hidden())
            .unwrap_err()
            .to_string();
        assert!(err.contains("uav.energy_budget_j"), "{bad}: {err}");
    }
    let text = r#"{"start": {"x": 0, "y": 0}, "clusters": [], "uav": {"x": 0, "y": 0, "energy_budget_j": -5}}"#;
    let err = Instance::from_json_str(text).unwrap_err().to_string();
    assert!(err.contains("uav.energy_budget_j = -5"), "{err}");
}

/// (packets, total AoI) of a plan, after checking it against its instance independently.
fn checked(plan: &Plan, instance: &Instance, strategy: Strategy) -> (f64, f64) {
    plan.check_against(instance, &params(strategy))
        .unwrap_or_else(|e| panic!("{strategy}: {e}\n{plan:?}"));
    let budget_j = instance.uav.and_then(|u| u.energy_budget_j).unwrap();
    assert!(
        plan.energy <= budget_j,
        "{strategy}: {} > {budget_j}",
        plan.energy
    );
    (plan.packets_collected(), plan.total_aoi)
}

proptest! {
    #![proptest_config(config(24))]

    /// Every strategy's plan fits, collects the optimum's packets and never beats its AoI.
    #[test]
    fn every_strategy_collects_the_optimum_packets_within_the_budget(
        clusters in 1usize..=9,
        seed in 0u64..1000,
        fraction in 0.2f64..1.1,
        in_flight in any::<bool>(),
    ) {
        let distribution = InstanceDistribution::default();
        let mut instance = match in_flight {
            true => distribution.generate_mid_mission(clusters, 200, seed),
            false => distribution.generate(clusters, seed),
        };
        let free = plan(Strategy::Exact, &instance);
        let state = instance.uav.unwrap_or(UavState::empty_at(instance.start));
        instance.uav = Some(UavState {
            energy_budget_j: Some(fraction * free.energy),
            ..state
        });
        let exact = plan(Strategy::Exact, &instance);
        if exact.status == PlanStatus::Infeasible {
            return Ok(());
        }
        let (optimum_packets, optimum_aoi) = checked(&exact, &instance, Strategy::Exact);
        for strategy in strategies() {
            let found = plan(strategy, &instance);
            let (packets, aoi) = checked(&found, &instance, strategy);
            prop_assert_eq!(packets, optimum_packets, "{}", strategy);
            prop_assert!(aoi >= optimum_aoi * (1.0 - 1e-9), "{strategy}: {aoi} < {optimum_aoi}");
        }
        // With the default `budget_exact_max_clusters`, a budget that binds on `ls`'s own plan
        // is planned exactly.
        let mut unbudgeted = instance.clone();
        unbudgeted.uav = Some(UavState { energy_budget_j: None, ..state });
        let budget_j = fraction * free.energy;
        if plan(Strategy::LocalSearch, &unbudgeted).energy > budget_j {
            let default = Planner::new(default_params(Strategy::LocalSearch))
                .unwrap()
                .plan(&instance, &Progress::hidden())
                .unwrap()
                .into_single()
                .unwrap();
            prop_assert_eq!(default.total_aoi, optimum_aoi);
            prop_assert_eq!(default.packets_collected(), optimum_packets);
        }
    }
}

fn fleet_instance(clusters: usize, seed: u64, budgets_j: [f64; 2]) -> Instance {
    let mut instance = InstanceDistribution::default().generate(clusters, seed);
    instance.uavs = Some(
        budgets_j
            .iter()
            .enumerate()
            .map(|(k, &budget_j)| FleetUav {
                id: format!("uav{k}"),
                energy_budget_j: Some(budget_j),
                ..FleetUav::default()
            })
            .collect(),
    );
    instance
}

fn fleet_plan(instance: &Instance, allocation: Allocation) -> FleetPlan {
    let mut planner = Planner::new(params(Strategy::LocalSearch)).unwrap();
    planner.set_allocation(allocation);
    planner.plan(instance, &Progress::hidden()).unwrap()
}

proptest! {
    #![proptest_config(config(12))]

    /// Every UAV's plan fits its own budget; every cluster is collected by one UAV or listed
    /// as skipped; the default split collects the exact split's packets.
    #[test]
    fn fleet_plans_fit_every_budget(
        clusters in 2usize..=7,
        seed in 0u64..1000,
        fractions in (0.15f64..0.8, 0.15f64..0.8),
    ) {
        let alone = plan(Strategy::Exact, &InstanceDistribution::default().generate(clusters, seed));
        let budgets = [fractions.0 * alone.energy, fractions.1 * alone.energy];
        let instance = fleet_instance(clusters, seed, budgets);
        let exact = fleet_plan(&instance, Allocation::Exact);
        let search = fleet_plan(&instance, Allocation::Search);
        for fleet in [&exact, &search] {
            let mut collected: Vec<u32> = fleet.skipped_cluster_ids.clone();
            let skipped_by_uavs = fleet.plans.iter().flat_map(|p| p.plan.skipped_cluster_ids.iter());
            prop_assert!(skipped_by_uavs.clone().all(|id| fleet.skipped_cluster_ids.contains(id)));
            for (k, uav) in fleet.plans.iter().enumerate() {
                let share: Vec<u32> = ids(&uav.plan).into_iter().chain(uav.plan.skipped_cluster_ids.iter().copied()).collect();
                let mut own = uav_aoi_planner::plan::fleet::share_instance(&instance, k, &[]);
                own.clusters = instance.clusters.iter().filter(|c| share.contains(&c.id)).copied().collect();
                uav.plan.check_against(&own, &params(Strategy::LocalSearch)).unwrap();
                prop_assert!(uav.plan.energy <= budgets[k]);
                collected.extend(ids(&uav.plan));
            }
            collected.sort_unstable();
            prop_assert_eq!(collected, (0..clusters as u32).collect::<Vec<_>>());
        }
        let packets = |f: &FleetPlan| f.plans.iter().map(|p| p.plan.packets_collected()).sum::<f64>();
        prop_assert_eq!(packets(&search), packets(&exact));
        prop_assert_eq!(exact.status == PlanStatus::Partial, !exact.skipped_cluster_ids.is_empty());
    }
}
