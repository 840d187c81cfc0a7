//! Missions in progress with every strategy: a plan from a UAV state, evaluated by the spec's
//! formula written out here independently of the crate's evaluation, claims what it costs.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use uav_aoi_planner::instance::{Instance, InstanceDistribution, UavState};
use uav_aoi_planner::params::PlannerParams;
use uav_aoi_planner::plan::{Plan, PlanStatus, Planner};
use uav_aoi_planner::progress::Progress;
use uav_aoi_planner::Params;

/// Every strategy this build has, with knobs small enough for property tests.
fn planners() -> Vec<Planner> {
    let learned: &[&str] = if cfg!(feature = "learned") {
        &[
            "greedy",
            "sampling",
            "beam",
            "sampling-ls",
            "ptr-greedy",
            "ptr-sampling",
            "reconstruct",
        ]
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
                    ga_iterations: 30,
                    sampling_width: 16,
                    beam_width: 4,
                    rc_replans: 8,
                    ..PlannerParams::default()
                },
                ..Params::default()
            })
            .unwrap()
        })
        .collect()
}

/// The spec's *Missions in progress* figures of a plan's waypoints:
/// total AoI = A + B T_fly(u, p_1) + sum_g (B + W_g)(T_hov(p_g) + T_fly(p_g, p_{g+1}))
///             - tau sum_m N_m (N_m - 1) / 2, with p_{M+1} = c0;
/// T_rem = T_fly(u, p_1) + sum_g (T_hov + T_fly); oldest = max(A_max + T_rem, T_rem - T_fly(u, p_1))
/// while packets are on board.
fn spec_figures(plan: &Plan, instance: &Instance, params: &Params) -> (f64, f64, f64) {
    let uav = instance.uav.unwrap_or_default();
    let fly = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1) / params.model.speed_mps;
    let base = (instance.start.x, instance.start.y);
    let mut points: Vec<(f64, f64)> = plan.waypoints.iter().map(|w| (w.x, w.y)).collect();
    points.push(base);
    let on_board = f64::from(uav.packets_on_board);
    let first_leg_s = fly((uav.x, uav.y), points[0]);
    let mut total = uav.age_on_board_s + on_board * first_leg_s;
    let mut remaining_s = first_leg_s;
    let mut collected = 0.0;
    let mut offset = 0.0;
    for (g, w) in plan.waypoints.iter().enumerate() {
        let n = f64::from(w.node_count);
        collected += n;
        offset += params.model.node_collection_time_s * n * (n - 1.0) / 2.0;
        let leg_s = w.hover_duration + fly(points[g], points[g + 1]);
        total += (on_board + collected) * leg_s;
        remaining_s += leg_s;
    }
    let since_first_hover_s = remaining_s - first_leg_s;
    let oldest = match uav.packets_on_board {
        0 => since_first_hover_s,
        _ => (uav.oldest_age_on_board_s + remaining_s).max(since_first_hover_s),
    };
    (total - offset, remaining_s, oldest)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: RngSeed::Fixed(2027),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_strategy_plans_what_the_spec_formula_gives(
        clusters in 1usize..8,
        seed in 0u64..1_000_000,
        max_packets in prop_oneof![Just(0u32), 1u32..500],
    ) {
        let params = Params::default();
        let instance = InstanceDistribution::default().generate_mid_mission(clusters, max_packets, seed);
        let mut optimum = None;
        for planner in planners() {
            let plan = planner.plan(&instance, &Progress::hidden()).unwrap()
            .into_single()
            .unwrap();
            let name = planner.strategy().name();
            prop_assert_eq!(plan.status, PlanStatus::Ok, "{}", name);
            plan.check_against(&instance, &params).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let (total, remaining_s, oldest) = spec_figures(&plan, &instance, &params);
            prop_assert!(close(plan.total_aoi, total), "{}: {} vs {}", name, plan.total_aoi, total);
            prop_assert!(close(plan.mission_time, remaining_s), "{}", name);
            prop_assert!(close(plan.oldest_aoi, oldest), "{}", name);
            // No strategy beats the exact optimum (it plans first).
            let optimum = *optimum.get_or_insert(plan.total_aoi);
            prop_assert!(plan.total_aoi >= optimum * (1.0 - 1e-12), "{} beats exact", name);
        }
    }
}

#[test]
fn without_a_state_the_plan_is_the_paper_plan() {
    let distribution = InstanceDistribution::default();
    for planner in planners() {
        let instance = distribution.generate(7, 3);
        let at_base = Instance {
            uav: Some(UavState::empty_at(instance.start)),
            ..instance.clone()
        };
        let before = planner
            .plan(&instance, &Progress::hidden())
            .unwrap()
            .into_single()
            .unwrap();
        let from_base = planner
            .plan(&at_base, &Progress::hidden())
            .unwrap()
            .into_single()
            .unwrap();
        assert_eq!(
            before.waypoints,
            from_base.waypoints,
            "{}",
            planner.strategy()
        );
        assert_eq!(before.total_aoi, from_base.total_aoi);
        // An empty UAV at the base is take-off: nothing on board, so the oldest packet is the
        // first one collected, as in the paper.
        assert_eq!(before.oldest_aoi, from_base.oldest_aoi);
        assert_eq!(before.departure, None);
    }
}
