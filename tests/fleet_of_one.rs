//! One UAV is a fleet of one: an instance with a `uav` (or neither `uav` nor `uavs`) and the
//! same UAV given as the one entry of `uavs` are planned alike, and the plans are bit for bit
//! those of the single-UAV planner before the two became one entry point (the fingerprints
//! below were taken with it, on this build's strategies; every field but `planning_time`).
//!
//! `FINGERPRINTS=print cargo test --release --test fleet_of_one` prints the table anew.

use uav_aoi_planner::instance::{FleetUav, Instance, InstanceDistribution, UavState};
use uav_aoi_planner::params::PlannerParams;
use uav_aoi_planner::plan::Plan;
use uav_aoi_planner::progress::Progress;
use uav_aoi_planner::{Params, Planner, Strategy};

/// The three cases: before take-off (9 clusters, inside `reconstruct`'s exact range), in
/// flight with data on board (14), and in flight under an energy budget that leaves clusters
/// out (9).
fn instances() -> Vec<(&'static str, Instance)> {
    let fresh = InstanceDistribution::default().generate(9, 1);
    let mut in_flight = InstanceDistribution::default().generate(12, 2);
    in_flight.uav = Some(UavState {
        x: 400.0,
        y: -250.0,
        packets_on_board: 35,
        age_on_board_s: 120.0,
        oldest_age_on_board_s: 60.0,
        energy_budget_j: None,
    });
    let mut budgeted = InstanceDistribution::default().generate(9, 3);
    budgeted.uav = Some(UavState {
        x: -300.0,
        y: 200.0,
        energy_budget_j: Some(60_000.0),
        ..UavState::default()
    });
    vec![
        ("fresh", fresh),
        ("in_flight", in_flight),
        ("budgeted", budgeted),
    ]
}

fn params(strategy: Strategy) -> Params {
    Params {
        planner: PlannerParams {
            strategy,
            seed: 5,
            ga_iterations: 300,
            sampling_width: 32,
            beam_width: 8,
            rc_replans: 40,
            ils_kicks: 200,
            // The local search stops on a stall long before this: never on the clock.
            ls_time_limit_s: 60.0,
            ..PlannerParams::default()
        },
        ..Params::default()
    }
}

/// FNV-1a of the plan's JSON without its wall-clock `planning_time`.
fn fingerprint(plan: &Plan) -> u64 {
    let mut json = serde_json::to_value(plan).unwrap();
    json.as_object_mut().unwrap().remove("planning_time");
    let text = json.to_string();
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |hash, byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// (strategy, case, fingerprint) of the single-UAV planner before one entry point.
const BEFORE: &[(&str, &str, u64)] = &[
    ("exact", "fresh", 0x599d5865574bf08d),
    ("exact", "in_flight", 0xad3ef2763bfcef5d),
    ("exact", "budgeted", 0x85267466f82c8087),
    ("ls", "fresh", 0x540699c90507d0ed),
    ("ls", "in_flight", 0xf4d2cb0a621850cf),
    ("ls", "budgeted", 0x02e7c23a16e27387),
    ("ils", "fresh", 0x7fe92d88f2986cfa),
    ("ils", "in_flight", 0x39d0b08f0bfaa80e),
    ("ils", "budgeted", 0xaf1b31b31a2994a8),
    ("ga", "fresh", 0x7ca09a4df53ae88a),
    ("ga", "in_flight", 0xdcb7249627beb1e9),
    ("ga", "budgeted", 0x09ae542c83b3f658),
    ("sa", "fresh", 0xd2e549510fe29881),
    ("sa", "in_flight", 0x4fbe7a82c82f520b),
    ("sa", "budgeted", 0x495a2a83733cf12c),
    ("greedy", "fresh", 0xf0a783d715f3ffb2),
    ("greedy", "in_flight", 0x850b7a0a5d5d019d),
    ("greedy", "budgeted", 0xb1eb9cd4f02e5e10),
    ("sampling", "fresh", 0x683601e4187351bd),
    ("sampling", "in_flight", 0xe7d6464b74b58778),
    ("sampling", "budgeted", 0x2851d4d1eadf8fbf),
    ("beam", "fresh", 0xe3d02ebce79fbab3),
    ("beam", "in_flight", 0x8cc1cd3a4a977683),
    ("beam", "budgeted", 0xfd9796fe58498cdd),
    ("sampling-ls", "fresh", 0x0d901dc7d1b4572f),
    ("sampling-ls", "in_flight", 0x0c92b44c65c2344e),
    ("sampling-ls", "budgeted", 0x0aec73cb8dc24d91),
    ("ptr-greedy", "fresh", 0x2d33c71cba711431),
    ("ptr-greedy", "in_flight", 0xbaa912b1bddc28c5),
    ("ptr-greedy", "budgeted", 0xc76b7fece6e114c3),
    ("ptr-sampling", "fresh", 0x5721b8bce5090ee2),
    ("ptr-sampling", "in_flight", 0x962b65e8f5244775),
    ("ptr-sampling", "budgeted", 0x84b10f6e8839d6e0),
    ("reconstruct", "fresh", 0xa9c86f392a68f896),
    ("reconstruct", "in_flight", 0xdde4cdbe7ccf50f2),
    ("reconstruct", "budgeted", 0x002474ca5b18631c),
];

/// The same instance with its UAV as the one entry of `uavs`, named `name`.
fn as_fleet_of_one(instance: &Instance, name: &str) -> Instance {
    let state = instance.uav.unwrap_or_default();
    let uav = FleetUav {
        id: name.to_owned(),
        x: instance.uav.map(|s| s.x),
        y: instance.uav.map(|s| s.y),
        base: None,
        packets_on_board: state.packets_on_board,
        age_on_board_s: state.age_on_board_s,
        oldest_age_on_board_s: state.oldest_age_on_board_s,
        energy_budget_j: state.energy_budget_j,
    };
    Instance {
        uav: None,
        uavs: Some(vec![uav]),
        ..instance.clone()
    }
}

#[test]
fn single_uav_plans_are_those_of_before() {
    let print = std::env::var("FINGERPRINTS").is_ok_and(|v| v == "print");
    let mut compared = 0;
    for strategy in Strategy::ALL {
        let Ok(planner) = Planner::new(params(strategy)) else {
            continue; // not in this build
        };
        for (case, instance) in instances() {
            let planned = planner.plan(&instance, &Progress::hidden()).unwrap();
            assert_eq!(planned.plans.len(), 1, "{planned:?}");
            assert_eq!(planned.plans[0].uav, "");
            assert_eq!(planned.total_aoi, planned.plans[0].plan.total_aoi);
            let plan = planned.into_single().unwrap();
            let got = fingerprint(&plan);
            if print {
                println!("    (\"{}\", \"{case}\", {got:#018x}),", strategy.name());
                continue;
            }
            let before = BEFORE
                .iter()
                .find(|(s, c, _)| *s == strategy.name() && *c == case);
            let (_, _, expected) = before.expect("a fingerprint for every strategy and case");
            assert_eq!(got, *expected, "{} on {case}: {plan:?}", strategy.name());
            compared += 1;

            // The same UAV as a fleet of one: the same plan, under its name.
            let fleet = as_fleet_of_one(&instance, "uav7");
            let planned = planner.plan(&fleet, &Progress::hidden()).unwrap();
            assert_eq!(planned.plans[0].uav, "uav7");
            let alike = planned.into_single().unwrap();
            assert_eq!(fingerprint(&alike), got, "{} on {case}", strategy.name());
        }
    }
    assert!(print || compared >= 12, "only {compared} plans compared");
}
