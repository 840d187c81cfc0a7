//! The session, the planner and the bridge together, with no DDS.

use super::*;
use crate::instance::InstanceDistribution;
use crate::interfaces::messages::{ClusterReport, Header, Plan as PlanMessage};
use crate::params::NodeParams;
use crate::px4::offboard::Phase;
use crate::px4::simulated_vehicle::SimulatedConfig;

/// The node's whole loop without DDS: the session decides, the planner plans, the bridge
/// flies the simulated PX4 and turns its telemetry into the session's inputs. What the
/// battery did, the plans published, and the flight.
struct ClosedLoop {
    flight: Flight,
    plans: Vec<PlanMessage>,
}

fn closed_loop(params: &Params, instance: &Instance, sim: SimulatedConfig) -> ClosedLoop {
    use crate::interfaces::plan_input::KeptPlanner;
    use crate::session::{Effect, Input, Planned, Session};
    use std::sync::Arc;

    let mut flight = Flight::new(params, sim, Some(ORIGIN.datum().unwrap()));
    let mut session = Session::new(params, flight.now);
    let mut planner = KeptPlanner::default();
    let mut inputs: Vec<Input<()>> = (instance.clusters.iter())
        .map(|c| Input::Report(ClusterReport::upsert(c, &params.node.frame_id)))
        .collect();
    let mut plans = Vec::new();
    while flight.phase() != Phase::Landed {
        assert!(flight.clock_s() < 600.0, "not landed: {:?}", flight.logs);
        let before = (flight.states.len(), flight.batteries.len());
        flight.step();
        let states = flight.states[before.0..].iter().cloned();
        inputs.extend(states.map(|state| Input::State { uav: 0, state }));
        let batteries = flight.batteries[before.1..].iter().cloned();
        inputs.extend(batteries.map(|battery| Input::Battery { uav: 0, battery }));
        let mut finished = Vec::new();
        for effect in session.turn(std::mem::take(&mut inputs), params, flight.now) {
            match effect {
                Effect::Plan(job) => {
                    let outcome = planner.plan(&job);
                    finished.push(Input::Planned(Planned {
                        job: Arc::from(job),
                        outcome,
                        improving: None,
                    }));
                }
                Effect::Publish { planned, plan_seq } => {
                    let part = planned.job.parts(&planned.outcome).remove(0);
                    let message = PlanMessage::from_plan(
                        &part.plan,
                        Header::default(),
                        plan_seq,
                        part.state,
                        false,
                    );
                    flight.bridge.plan(&message);
                    plans.push(message);
                }
                _ => {}
            }
        }
        inputs.extend(finished);
    }
    ClosedLoop { flight, plans }
}

#[test]
fn a_battery_draining_faster_than_modelled_replans_skips_clusters_and_lands_with_energy_left() {
    let flight_power_w = crate::model::energy::PowerModel::new(&params()).flight_power_w(15.0);
    let instance = InstanceDistribution {
        side_m: 600.0,
        fixed_node_count: Some(10),
    }
    .generate(6, 4);
    let planned = plan_of(&instance, &params());
    // A battery the planned mission would use a third of, spent 3.5 x faster than modelled
    // (the simulated vehicle draws the model's flight power, times 3.5, whenever armed).
    let capacity_j = 3.0 * planned.energy;
    let params = Params {
        node: NodeParams {
            battery_capacity_j: capacity_j,
            ..(params()).node
        },
        ..params()
    };
    let sim = SimulatedConfig {
        battery_drain_per_s: 3.5 * flight_power_w / capacity_j,
        ..SimulatedConfig::new(ORIGIN, params.model.speed_mps)
    };
    let run = closed_loop(&params, &instance, sim);
    let flight = &run.flight;
    let collected = flight.states.last().unwrap().collected_cluster_ids.len();
    let skipped: Vec<&PlanMessage> = (run.plans.iter())
        .filter(|p| !p.skipped_cluster_ids.is_empty())
        .collect();
    eprintln!(
        "{} plans, {} skipping clusters; collected {collected} of 6; landed with {:.1} % left",
        run.plans.len(),
        skipped.len(),
        100.0 * flight.px4.battery_remaining
    );
    assert!(
        !skipped.is_empty(),
        "the node replanned within the shrinking budget"
    );
    assert!(collected < 6, "clusters were skipped");
    assert!(collected >= 1);
    assert!(flight.px4.landed && !flight.px4.armed);
    let off_m = flight.px4.position[0].hypot(flight.px4.position[1]);
    assert!(
        off_m < params.node.px4_acceptance_radius_m,
        "landed {off_m} m from the base"
    );
    assert!(
        flight.px4.battery_remaining > 0.0,
        "landed with energy left"
    );
}
