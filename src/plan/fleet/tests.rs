use super::*;
use crate::evaluation::tests::worked_example;
use crate::instance::{FleetUav, InstanceDistribution, PlanarPoint};
use crate::params::PlannerParams;
use crate::plan::Planner;

fn fleet_of(instance: Instance, ids: &[&str]) -> Instance {
    Instance {
        datum: None,
        uavs: Some(
            ids.iter()
                .map(|id| FleetUav {
                    id: (*id).to_owned(),
                    ..FleetUav::default()
                })
                .collect(),
        ),
        ..instance
    }
}

/// `strategy`'s plan of `instance`, a fleet split by `allocation`.
fn plan_by(
    strategy: Strategy,
    allocation: Allocation,
    instance: &Instance,
) -> Result<FleetPlan, PlanError> {
    let mut planner = Planner::new(Params {
        planner: PlannerParams {
            strategy,
            ..PlannerParams::default()
        },
        ..Params::default()
    })
    .unwrap();
    planner.set_allocation(allocation);
    planner.plan(instance, &Progress::hidden())
}

/// Every cluster on exactly one UAV; every UAV's plan checks out against its own share.
fn assert_valid(plan: &FleetPlan, instance: &Instance) {
    let mut ids: Vec<u32> = plan
        .plans
        .iter()
        .flat_map(|p| p.plan.waypoints.iter().map(|w| w.cluster_id))
        .collect();
    ids.sort_unstable();
    let mut expected: Vec<u32> = instance.clusters.iter().map(|c| c.id).collect();
    expected.sort_unstable();
    assert_eq!(ids, expected);
    let params = Params::default();
    for (k, uav_plan) in plan.plans.iter().enumerate() {
        let share: Vec<usize> = uav_plan
            .plan
            .waypoints
            .iter()
            .map(|w| {
                instance
                    .clusters
                    .iter()
                    .position(|c| c.id == w.cluster_id)
                    .unwrap()
            })
            .collect();
        let own = share_instance(instance, k, &share);
        if !share.is_empty() {
            uav_plan.plan.check_against(&own, &params).unwrap();
        }
    }
    let total: f64 = plan.plans.iter().map(|p| p.plan.total_aoi).sum();
    assert!((plan.total_aoi - total).abs() <= 1e-9 * total.max(1.0));
}

#[test]
fn worked_example_two_uavs() {
    let instance = fleet_of(worked_example(), &["uav1", "uav2"]);
    for allocation in [Allocation::Exact, Allocation::Search] {
        let plan = plan_by(Strategy::Exact, allocation, &instance).unwrap();
        assert_valid(&plan, &instance);
        // The spec rounds to 4541.71 s.
        assert!(
            (plan.total_aoi - 4541.71).abs() < 0.05,
            "{allocation:?}: {}",
            plan.total_aoi
        );
        let mut shares: Vec<Vec<u32>> = plan
            .plans
            .iter()
            .map(|p| {
                let mut ids: Vec<u32> = p.plan.waypoints.iter().map(|w| w.cluster_id).collect();
                ids.sort_unstable();
                ids
            })
            .collect();
        shares.sort();
        assert_eq!(shares, vec![vec![0, 1], vec![2]], "{allocation:?}");
    }
    let solo = fleet_of(worked_example(), &["solo"]);
    let alone = plan_by(Strategy::Exact, Allocation::Search, &solo).unwrap();
    assert!(
        (alone.total_aoi - 6021.54).abs() < 0.01,
        "{}",
        alone.total_aoi
    );
}

#[test]
fn search_is_near_the_optimum_and_beats_the_sweep() {
    let distribution = InstanceDistribution::default();
    for seed in 0..3 {
        let instance = fleet_of(distribution.generate(7, 50 + seed), &["a", "b"]);
        let optimum = plan_by(Strategy::Exact, Allocation::Exact, &instance).unwrap();
        let searched = plan_by(Strategy::Exact, Allocation::Search, &instance).unwrap();
        assert_valid(&searched, &instance);
        assert!(searched.total_aoi >= optimum.total_aoi * (1.0 - 1e-12));
        assert!(
            searched.total_aoi <= optimum.total_aoi * 1.02,
            "seed {seed}"
        );
    }
    let instance = fleet_of(distribution.generate(30, 7), &["a", "b", "c"]);
    let sweep = plan_by(Strategy::LocalSearch, Allocation::Sweep, &instance).unwrap();
    let searched = plan_by(Strategy::LocalSearch, Allocation::Search, &instance).unwrap();
    assert_valid(&sweep, &instance);
    assert_valid(&searched, &instance);
    assert!(
        searched.total_aoi < sweep.total_aoi,
        "{} vs {}",
        searched.total_aoi,
        sweep.total_aoi
    );
    let again = plan_by(Strategy::LocalSearch, Allocation::Search, &instance).unwrap();
    assert_eq!(
        again
            .plans
            .iter()
            .map(|p| &p.plan.waypoints)
            .collect::<Vec<_>>(),
        searched
            .plans
            .iter()
            .map(|p| &p.plan.waypoints)
            .collect::<Vec<_>>(),
        "deterministic"
    );
}

#[test]
fn uavs_in_flight_and_idle_ones() {
    let mut instance = fleet_of(worked_example(), &["busy", "idle"]);
    let uavs = instance.uavs.as_mut().unwrap();
    uavs[0].x = Some(1500.0);
    uavs[0].y = Some(500.0);
    uavs[0].packets_on_board = 15;
    uavs[0].age_on_board_s = 3000.0;
    uavs[1].base = Some(PlanarPoint {
        x: 5000.0,
        y: 5000.0,
    });
    let plan = plan_by(Strategy::Exact, Allocation::Exact, &instance).unwrap();
    assert_valid(&plan, &instance);
    // The idle UAV's base is far away: the busy one collects everything, from its state.
    assert_eq!(plan.plans[1].plan.waypoints.len(), 0);
    assert_eq!(plan.plans[1].plan.total_aoi, 0.0);
    assert!((plan.plans[0].plan.total_aoi - 11994.2246).abs() < 1e-3);
    assert_eq!(plan.status, PlanStatus::Ok);

    // No clusters at all: the busy UAV flies home with what it carries.
    instance.clusters.clear();
    let home = plan_by(Strategy::LocalSearch, Allocation::Search, &instance).unwrap();
    assert_eq!(home.status, PlanStatus::NoClusters);
    let home_s = (1500.0f64.powi(2) + 500.0f64.powi(2)).sqrt() / 15.0;
    assert!((home.total_aoi - (3000.0 + 15.0 * home_s)).abs() < 1e-9);
}

#[test]
fn bad_fleets_are_refused_by_name() {
    let base = r#""start": {"x": 0, "y": 0}, "clusters": []"#;
    let cases = [
        (r#""uavs": [{"id": "a"}, {"id": "a"}]"#, "uavs[1].id"),
        (r#""uavs": [{"id": ""}]"#, "uavs[0].id"),
        (r#""uavs": []"#, "at least one UAV"),
        (r#""uavs": [{"id": "a", "x": 3}]"#, "give both x and y"),
        (
            r#""uavs": [{"id": "a", "packets_on_board": 2, "age_on_board_s": -1}]"#,
            "uavs[0].age_on_board_s = -1",
        ),
        (
            r#""uavs": [{"id": "a"}], "uav": {"x": 0, "y": 0}"#,
            "not both",
        ),
        (r#""uavs": [{"name": "a"}]"#, "unknown field `name`"),
    ];
    for (fleet, expected) in cases {
        let text = format!("{{{base}, {fleet}}}");
        let message = Instance::from_json_str(&text).unwrap_err().to_string();
        assert!(message.contains(expected), "{fleet}\n -> {message}");
    }
    let far = Instance::from_json_str(&format!(
        r#"{{{base}, "uavs": [{{"id": "a", "base": {{"x": 5e6, "y": 0}}}}]}}"#
    ))
    .unwrap();
    let refused = plan_by(Strategy::LocalSearch, Allocation::Search, &far).unwrap_err();
    assert!(refused.to_string().contains("uavs[0].base.x"), "{refused}");
}

#[cfg(feature = "learned")]
#[test]
fn a_fleet_plan_divides_one_plans_budget_among_its_uavs() {
    // A budget that binds (no stall ends the searches first) and shares above the exact size.
    let params = Params {
        planner: PlannerParams {
            strategy: Strategy::Reconstruct,
            rc_replans: 16,
            rc_max_stall: 1000,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    let instance = fleet_of(InstanceDistribution::default().generate(80, 3), &["a", "b"]);
    let mut sweeping = Planner::new(params.clone()).unwrap();
    sweeping.set_allocation(Allocation::Sweep);
    let fleet = sweeping.plan(&instance, &Progress::hidden()).unwrap();
    assert_valid(&fleet, &instance);
    let shares = allocation::sweep_shares(
        &instance
            .clusters
            .iter()
            .map(|c| Point2::new(c.x, c.y))
            .collect::<Vec<_>>(),
        Point2::new(instance.start.x, instance.start.y),
        0,
        &[0, 1],
    );
    let mut full_budget_differs = false;
    for (k, share) in shares.iter().enumerate() {
        assert!(share.len() > params.planner.rc_exact_max_clusters as usize);
        let own = share_instance(&instance, k, share);
        let alone = |rc_replans, rc_finish_kicks| {
            Planner::new(Params {
                planner: PlannerParams {
                    rc_replans,
                    rc_finish_kicks,
                    ..params.planner.clone()
                },
                ..params.clone()
            })
            .unwrap()
            .plan(&own, &Progress::hidden())
            .unwrap()
            .plans
            .remove(0)
            .plan
            .waypoints
        };
        // 16 replans and the finish's kicks, times 40 of 80 clusters.
        let finish_kicks = params.planner.rc_finish_kicks / 2;
        assert_eq!(
            fleet.plans[k].plan.waypoints,
            alone(8, finish_kicks),
            "uav {k}"
        );
        full_budget_differs |= alone(16, params.planner.rc_finish_kicks) != alone(8, finish_kicks);
    }
    assert!(full_budget_differs, "the test must see the budget matter");
}

/// Determinism: for a given seed, a plan is the same twice with 1 and with 2
/// threads, and the same across thread counts (`parallel`); a fleet's shares included.
#[cfg(feature = "learned")]
#[test]
fn plans_are_the_same_with_every_thread_count() {
    let single = InstanceDistribution::default().generate(90, 4);
    let fleet = fleet_of(
        InstanceDistribution::default().generate(70, 5),
        &["a", "b", "c"],
    );
    let params_with = |planning_threads| Params {
        planner: PlannerParams {
            strategy: Strategy::Reconstruct,
            rc_replans: 60,
            planning_threads,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    let plans = |planning_threads| {
        let params = params_with(planning_threads);
        let planner = Planner::new(params).unwrap();
        let alone = planner.plan(&single, &Progress::hidden()).unwrap();
        let shares = planner.plan(&fleet, &Progress::hidden()).unwrap();
        assert_valid(&shares, &fleet);
        let waypoints: Vec<_> = shares.plans.into_iter().map(|p| p.plan.waypoints).collect();
        (alone.plans[0].plan.waypoints.clone(), waypoints)
    };
    let one = plans(1);
    assert_eq!(one.0.len(), 90);
    for threads in [1, 2, 2, 3] {
        assert_eq!(plans(threads), one, "{threads} threads");
    }
}

/// Above the sizes where the split of the most packets is computed exactly, the search prices
/// energy itself: two UAVs whose budgets are 0.7 and 1.3 times what a UAV of the unbudgeted
/// split spends get shares they can fly, so the fleet collects every packet (the split searched
/// for AoI alone, its skipped clusters then moved one at a time, left 5.8 % of them behind).
#[test]
fn the_search_gives_the_uav_with_energy_to_spare_more_at_forty_clusters() {
    // `ils` counts kicks, not seconds: the same plans on a loaded machine.
    let mut instance = fleet_of(InstanceDistribution::default().generate(40, 5), &["a", "b"]);
    let free = plan_by(Strategy::IteratedLocalSearch, Allocation::Search, &instance).unwrap();
    let mean_j = free.energy / 2.0;
    for (uav, fraction) in instance.uavs.iter_mut().flatten().zip([0.7, 1.3]) {
        uav.energy_budget_j = Some(fraction * mean_j);
    }
    let plan = plan_by(Strategy::IteratedLocalSearch, Allocation::Search, &instance).unwrap();
    for uav_plan in &plan.plans {
        let budget_j = uav_plan.plan.energy_budget_j.unwrap();
        assert!(uav_plan.plan.energy <= budget_j * (1.0 + 1e-9));
    }
    let collected: f64 = plan.plans.iter().map(|p| p.plan.packets_collected()).sum();
    let all: f64 = instance
        .clusters
        .iter()
        .map(|c| f64::from(c.node_count))
        .sum();
    assert_eq!(collected, all, "every packet: {:?}", plan.status);
    let on = |k: usize| plan.plans[k].plan.waypoints.len();
    assert!(
        on(1) > on(0),
        "b, with the larger battery, flies more: {} and {}",
        on(0),
        on(1)
    );
}
