use super::*;
use crate::interfaces::messages::{ClusterReport, Header, Point};

fn state(sec: i32, x: f64, collected: &[u32]) -> UavStateMessage {
    UavStateMessage {
        header: Header {
            stamp: Time { sec, nanosec: 0 },
            frame_id: "map".to_owned(),
        },
        position: Point { x, y: 0.0, z: 0.0 },
        collected_cluster_ids: collected.to_vec(),
        packets_on_board: 10,
        age_on_board_s: 100.0,
        oldest_age_on_board_s: 20.0,
        energy_remaining_j: f64::NAN,
    }
}

const UNLIMITED: Battery = Battery {
    capacity_j: 0.0,
    reserve_fraction: 0.2,
};

fn clusters(ids: &[u32]) -> ClusterSet {
    let mut set = ClusterSet::new("map", 100, 1e6);
    for &id in ids {
        let report = ClusterReport {
            cluster_id: id,
            position: Point {
                x: f64::from(id) * 100.0,
                y: 0.0,
                z: 0.0,
            },
            node_count: 5,
            ..ClusterReport::default()
        };
        set.apply(&report).unwrap();
    }
    set
}

#[test]
fn collected_clusters_leave_the_plan_and_only_their_change_replans() {
    let origin = PlanarPoint { x: 0.0, y: 0.0 };
    let known = clusters(&[1, 2, 3]);
    let mut mission = Mission::new("map", 1e6);
    let (before, reference) = mission.instance(&known, origin, &UNLIMITED);
    assert_eq!(
        (before.clusters.len(), before.uav, reference),
        (3, None, None)
    );

    assert_eq!(
        mission.apply(&state(5, 50.0, &[2, 99])).unwrap(),
        StateChange::Collected
    );
    let (during, reference) = mission.instance(&known, origin, &UNLIMITED);
    let ids: Vec<u32> = during.clusters.iter().map(|c| c.id).collect();
    assert_eq!(ids, vec![1, 3]);
    assert_eq!(during.uav.unwrap().x, 50.0);
    assert_eq!(reference.unwrap().seq, 1);

    // Same collected set, in another order, further along: no replan needed.
    assert_eq!(
        mission.apply(&state(5, 60.0, &[99, 2])).unwrap(),
        StateChange::Moved
    );
    assert_eq!(
        mission.apply(&state(6, 70.0, &[2, 99, 3])).unwrap(),
        StateChange::Collected
    );
    assert_eq!(mission.accepted(), 3);
    assert_eq!(
        mission.instance(&known, origin, &UNLIMITED).1.unwrap().seq,
        3
    );
}

#[test]
fn bad_and_older_states_change_nothing() {
    let mut mission = Mission::new("map", 1e6);
    mission.apply(&state(10, 50.0, &[1])).unwrap();
    let kept = mission.clone();
    let older = mission.apply(&state(9, 60.0, &[])).unwrap_err();
    assert!(older.to_string().contains("older"), "{older}");
    let mut far = state(11, 2e6, &[]);
    let outside = mission.apply(&far).unwrap_err();
    assert!(outside.to_string().contains("uav.x = 2000000"), "{outside}");
    far.position.x = f64::NAN;
    assert!(mission
        .apply(&far)
        .unwrap_err()
        .to_string()
        .contains("finite"));
    let mut negative = state(11, 0.0, &[]);
    negative.age_on_board_s = -1.0;
    let message = mission.apply(&negative).unwrap_err().to_string();
    assert!(
        message.contains("uav_state.age_on_board_s = -1"),
        "{message}"
    );
    let mut framed = state(11, 0.0, &[]);
    framed.header.frame_id = "odom".to_owned();
    assert!(matches!(
        mission.apply(&framed),
        Err(StateError::Frame { .. })
    ));
    assert_eq!(mission, kept);
}

#[test]
fn a_geographic_state_is_placed_through_the_datum() {
    let datum = Datum::new(47.397742, 8.545594, 488.0, crate::geo::Geodesy::Px4Aeqd).unwrap();
    let mut mission = Mission::new("map", 1e6);
    let mut located = state(10, 47.41, &[1]);
    located.header.frame_id = super::super::cluster_set::GEOGRAPHIC_FRAME_ID.to_owned();
    located.position.y = 8.56;
    let refused = mission.apply(&located).unwrap_err().to_string();
    assert!(
        refused.starts_with("uav_state: header.frame_id \"wgs84\""),
        "{refused}"
    );
    assert_eq!(mission.accepted(), 0);
    mission.apply_located(&located, Some(&datum)).unwrap();
    let (instance, _) =
        mission.instance(&clusters(&[]), PlanarPoint { x: 0.0, y: 0.0 }, &UNLIMITED);
    let uav = instance.uav.unwrap();
    assert!(
        (uav.x - 1084.064).abs() < 5e-4 && (uav.y - 1363.128).abs() < 5e-4,
        "{uav:?}"
    );
}

fn battery_message(percentage: f32, charge: f32, voltage: f32) -> BatteryState {
    BatteryState {
        percentage,
        charge,
        voltage,
        present: true,
        ..BatteryState::default()
    }
}

#[test]
fn battery_states_give_energy_as_the_message_defines_it() {
    let battery = Battery {
        capacity_j: 3.6e5,
        reserve_fraction: 0.2,
    };
    let nan = f32::NAN;
    let energy = |m: BatteryState| battery.remaining_j(&m);
    assert_eq!(energy(battery_message(0.5, nan, nan)), Ok(1.8e5));
    // percentage first; charge (Ah) x voltage (V) when it is not measured.
    assert_eq!(energy(battery_message(0.5, 2.0, 25.0)), Ok(1.8e5));
    assert_eq!(energy(battery_message(nan, 2.0, 25.0)), Ok(1.8e5));
    assert_eq!(
        energy(battery_message(nan, nan, 25.0)),
        Err(BatteryError::Unmeasured)
    );
    let percent = energy(battery_message(50.0, nan, nan))
        .unwrap_err()
        .to_string();
    assert!(
        percent.contains("percentage = 50: must lie in 0..=1"),
        "{percent}"
    );
    let negative = energy(battery_message(nan, -1.0, 25.0))
        .unwrap_err()
        .to_string();
    assert!(negative.contains("charge = -1"), "{negative}");
    let absent = BatteryState {
        present: false,
        ..battery_message(0.5, nan, nan)
    };
    assert_eq!(energy(absent), Err(BatteryError::NotPresent));
    // Without a capacity a percentage says nothing in joules.
    let unlimited = Battery {
        capacity_j: 0.0,
        ..battery
    };
    assert!(matches!(
        unlimited.remaining_j(&battery_message(0.5, nan, nan)),
        Err(BatteryError::NoCapacity { .. })
    ));
    assert_eq!(
        unlimited.remaining_j(&battery_message(0.5, 2.0, 25.0)),
        Ok(1.8e5)
    );
}

#[test]
fn the_budget_is_the_newest_energy_less_the_reserve() {
    let battery = Battery {
        capacity_j: 1000.0,
        reserve_fraction: 0.2,
    };
    let known = clusters(&[1, 2]);
    let origin = PlanarPoint { x: 0.0, y: 0.0 };
    let mut mission = Mission::new("map", 1e6);
    // Before any report: a full battery, from the base.
    let (instance, _) = mission.instance(&known, origin, &battery);
    assert_eq!(instance.uav.unwrap().energy_budget_j, Some(800.0));
    let (unlimited, _) = mission.instance(
        &known,
        origin,
        &Battery {
            capacity_j: 0.0,
            ..battery
        },
    );
    assert_eq!(unlimited.uav, None);
    // A state's energy, then a battery report: the newest wins.
    let mut reported = state(1, 50.0, &[1]);
    reported.energy_remaining_j = 700.0;
    mission.apply(&reported).unwrap();
    assert_eq!(mission.budget_j(&battery), Some(500.0));
    let nan = f32::NAN;
    mission
        .apply_battery(&battery_message(0.3, nan, nan), &battery)
        .unwrap();
    assert!((mission.budget_j(&battery).unwrap() - 100.0).abs() < 1e-3);
    // NaN in a state keeps what is known; below the reserve the budget is zero.
    mission.apply(&state(2, 60.0, &[1])).unwrap();
    assert!((mission.budget_j(&battery).unwrap() - 100.0).abs() < 1e-3);
    mission
        .apply_battery(&battery_message(0.1, nan, nan), &battery)
        .unwrap();
    assert_eq!(mission.budget_j(&battery), Some(0.0));
    let (instance, _) = mission.instance(&known, origin, &battery);
    let uav = instance.uav.unwrap();
    assert_eq!((uav.x, uav.energy_budget_j), (60.0, Some(0.0)));
    // A bad energy is refused by name and changes nothing.
    let kept = mission.clone();
    let mut bad = state(3, 70.0, &[1]);
    bad.energy_remaining_j = -5.0;
    let message = mission.apply(&bad).unwrap_err().to_string();
    assert!(
        message.contains("uav_state.energy_remaining_j = -5"),
        "{message}"
    );
    assert_eq!(mission, kept);
    // The energy survives a snapshot.
    let mut restored = Mission::new("map", 1e6);
    restored.restore(mission.snapshot()).unwrap();
    assert_eq!(restored.budget_j(&battery), mission.budget_j(&battery));
}
