//! A whole plan flown: every hover, the commands, the landing, the AoI.

use super::*;
use crate::px4::offboard::Phase;
use crate::px4::simulated_vehicle::SimulatedConfig;

/// Flies `plan` from the ground to the landing; the flight and the AoI of its track.
fn fly_whole_plan(params: &Params, plan: &PlanMessage, sim: SimulatedConfig) -> (Flight, f64) {
    let mut flight = Flight::new(params, sim, Some(ORIGIN.datum().unwrap()));
    flight.bridge.plan(plan);
    flight.run_until(3000.0, |f| f.phase() == Phase::Landed);
    let flown = flown_total_aoi(&flight.track, plan, params);
    (flight, flown)
}

#[test]
fn the_bridge_flies_a_whole_plan_and_its_aoi_is_the_plan_s_less_what_braking_costs() {
    let params = params();
    let plan = plan_of(&five_heads_over_a_kilometre(), &params);
    let sim = SimulatedConfig::new(ORIGIN, params.model.speed_mps);
    let acceleration = sim.max_acceleration_mps2;
    let (flight, flown) = fly_whole_plan(&params, &plan, sim.clone());

    assert!(flight.errors().is_empty(), "{:?}", flight.errors());
    let last = flight.states.last().unwrap();
    let mut collected = last.collected_cluster_ids.clone();
    collected.sort_unstable();
    assert_eq!(
        collected,
        (0..5).collect::<Vec<u32>>(),
        "every cluster collected"
    );
    // Offboard asked for after the stream ran, then armed, then landed.
    assert_eq!(
        flight.commands,
        [
            VEHICLE_CMD_DO_SET_MODE,
            VEHICLE_CMD_COMPONENT_ARM_DISARM,
            VEHICLE_CMD_NAV_LAND
        ]
    );
    assert!(!flight.px4.armed && flight.px4.landed);
    let landed_m = flight.px4.position[0].hypot(flight.px4.position[1]);
    assert!(
        landed_m < params.node.px4_acceptance_radius_m,
        "landed {landed_m} m from the base"
    );
    // Every hover at its point for at least its duration.
    for waypoint in &plan.waypoints {
        let hover_s = f64::from(waypoint.hover_duration.sec)
            + f64::from(waypoint.hover_duration.nanosec) * 1e-9;
        let within: f64 = (flight.track.windows(2))
            .filter(|pair| {
                let p = pair[1].1;
                let (dx, dy) = (p[0] - waypoint.position.x, p[1] - waypoint.position.y);
                dx.hypot(dy).hypot(p[2] - params.model.height_m)
                    <= params.node.px4_acceptance_radius_m
            })
            .map(|pair| pair[1].0 - pair[0].0)
            .sum();
        assert!(
            within >= hover_s,
            "cluster {}: {within} s < {hover_s} s",
            waypoint.cluster_id
        );
    }
    // The model flies at v from the first instant; a vehicle that accelerates at a loses up
    // to v / a on every leg (starting and stopping), so each packet ages by that for every
    // leg after its hover.
    let braking_s = params.model.speed_mps / acceleration;
    let legs = plan.waypoints.len() + 1;
    let braking_aoi: f64 = (plan.waypoints.iter().enumerate())
        .map(|(i, w)| f64::from(w.node_count) * (legs - 1 - i) as f64 * braking_s)
        .sum();
    let gap = (flown - plan.total_aoi) / plan.total_aoi;
    eprintln!(
        "a = {acceleration} m/s^2: flown total AoI {flown:.1} s, planned {:.1} s ({:+.2} %), \
         planned with braking {:.1} s",
        plan.total_aoi,
        100.0 * gap,
        plan.total_aoi + braking_aoi
    );
    assert!(
        flown >= 0.99 * plan.total_aoi,
        "flown {flown} s, planned {}",
        plan.total_aoi
    );
    assert!(
        flown <= 1.01 * (plan.total_aoi + braking_aoi),
        "flown {flown} s"
    );

    // A vehicle that reaches v at once (a = 500 m/s^2) flies the model's AoI within 1 %.
    let agile = SimulatedConfig {
        max_acceleration_mps2: 500.0,
        ..sim
    };
    let (_, flown) = fly_whole_plan(&params, &plan, agile);
    let gap = (flown - plan.total_aoi) / plan.total_aoi;
    eprintln!(
        "a = 500 m/s^2: flown total AoI {flown:.1} s ({:+.2} %)",
        100.0 * gap
    );
    assert!(
        gap.abs() <= 0.01,
        "flown {flown} s against planned {} s",
        plan.total_aoi
    );
}
