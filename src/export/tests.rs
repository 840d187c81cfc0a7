use super::*;
use crate::evaluation::tests::{worked_example, worked_example_in_flight};
use crate::geo::Geodesy;
use crate::params::{Params, PlannerParams};
use crate::progress::Progress;
use crate::{Instance, Planner};

fn zurich() -> Datum {
    Datum::new(47.397742, 8.545594, 488.0, Geodesy::Wgs84Enu).unwrap()
}

fn plan_of(instance: &Instance) -> Plan {
    let params = Params {
        planner: PlannerParams {
            strategy: crate::Strategy::Exact,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    Planner::new(params)
        .unwrap()
        .plan(instance, &Progress::hidden())
        .unwrap()
        .into_single()
        .unwrap()
}

fn located(mut instance: Instance) -> Instance {
    instance.datum = Some(zurich());
    instance
}

fn mission_of(plan: &Plan) -> Mission {
    Mission::of_plan("plan", None, plan, None, Params::default().model.speed_mps).unwrap()
}

#[test]
fn a_plan_with_a_datum_locates_every_position() {
    let plan = plan_of(&located(worked_example()));
    assert_eq!(plan.datum, Some(zurich()));
    let start = plan.start.geographic.unwrap();
    assert_eq!(
        (start.latitude_deg, start.longitude_deg),
        (47.397742, 8.545594)
    );
    assert_eq!(start.altitude_m, 488.0 + plan.start.z);
    for waypoint in &plan.waypoints {
        let point = waypoint.geographic.unwrap();
        let (x, y) = zurich()
            .to_local("w", point.latitude_deg, point.longitude_deg)
            .unwrap();
        assert!((x - waypoint.x).hypot(y - waypoint.y) < 1e-6);
    }
    let text = serde_json::to_string(&plan).unwrap();
    assert!(text.contains("\"latitude_deg\"") && text.contains("\"datum\""));
    assert_eq!(serde_json::from_str::<Plan>(&text).unwrap(), plan);
    let without = plan_of(&worked_example());
    assert!(!serde_json::to_string(&without)
        .unwrap()
        .contains("latitude_deg"));
}

#[test]
fn the_mission_takes_off_sets_the_speed_holds_at_each_hover_point_and_returns() {
    let plan = plan_of(&located(worked_example()));
    let mission = mission_of(&plan);
    let items = mission.items();
    let commands: Vec<u16> = items.iter().map(|item| item.command).collect();
    let mut expected = vec![mavlink::NAV_TAKEOFF, mavlink::DO_CHANGE_SPEED];
    expected.extend(plan.waypoints.iter().map(|_| mavlink::NAV_WAYPOINT));
    expected.push(mavlink::NAV_RETURN_TO_LAUNCH);
    assert_eq!(commands, expected);
    assert_eq!(items[1].params[1], Params::default().model.speed_mps);
    for (item, waypoint) in items[2..].iter().zip(&plan.waypoints) {
        assert_eq!(item.params[0], waypoint.hover_duration);
        assert_eq!(item.params[6], waypoint.z);
        let point = waypoint.geographic.unwrap();
        assert_eq!(
            (item.params[4], item.params[5]),
            (point.latitude_deg, point.longitude_deg)
        );
    }
    // In flight, the UAV is airborne: no take-off.
    let in_flight = mission_of(&plan_of(&located(worked_example_in_flight())));
    assert!(in_flight.departure.is_some());
    assert_eq!(in_flight.items()[0].command, mavlink::DO_CHANGE_SPEED);
}

#[test]
fn every_format_carries_the_hover_points() {
    let mission = mission_of(&plan_of(&located(worked_example())));
    let first = &mission.hover_points[0].position;
    let qgc: serde_json::Value =
        serde_json::from_str(&MissionFormat::QgcPlan.render(&mission)).unwrap();
    assert_eq!(qgc["fileType"], "Plan");
    let items = qgc["mission"]["items"].as_array().unwrap();
    assert_eq!(items.len(), mission.items().len());
    assert_eq!(items[0]["params"][3], serde_json::Value::Null);
    assert_eq!(items[2]["params"][4], first.latitude_deg);
    assert_eq!(qgc["mission"]["plannedHomePosition"][2], 488.0);

    let wpl = MissionFormat::MavlinkWpl.render(&mission);
    let lines: Vec<&str> = wpl.lines().collect();
    assert_eq!(lines[0], "QGC WPL 110");
    assert_eq!(lines.len(), 2 + mission.items().len());
    for line in &lines[1..] {
        assert_eq!(line.split('\t').count(), 12, "{line}");
    }
    let fields: Vec<f64> = lines[4].split('\t').map(|f| f.parse().unwrap()).collect();
    assert_eq!(
        (fields[8], fields[9]),
        (first.latitude_deg, first.longitude_deg)
    );

    let geojson: serde_json::Value =
        serde_json::from_str(&MissionFormat::Geojson.render(&mission)).unwrap();
    let features = geojson["features"].as_array().unwrap();
    assert_eq!(features.len(), 2 + mission.hover_points.len());
    assert_eq!(
        features[2]["geometry"]["coordinates"],
        serde_json::json!([first.longitude_deg, first.latitude_deg])
    );
    let kml = MissionFormat::Kml.render(&mission);
    assert!(kml.contains(&format!("{},{},", first.longitude_deg, first.latitude_deg)));
    assert_eq!(
        kml.matches("<Placemark>").count(),
        2 + mission.hover_points.len()
    );
}

#[test]
fn plans_that_cannot_become_missions_say_why() {
    let plan = plan_of(&worked_example());
    let speed = Params::default().model.speed_mps;
    let other = Datum::new(47.0, 8.0, 400.0, Geodesy::Px4Aeqd).unwrap();
    let failed = Plan::failed("ls", &worked_example(), &Params::default(), "solver broke");
    let errors = [
        Mission::of_plan("plan", None, &plan, None, speed).unwrap_err(),
        Mission::of_plan(
            "plan",
            None,
            &plan_of(&located(worked_example())),
            Some(other),
            speed,
        )
        .unwrap_err(),
        Mission::of_plan("plan", None, &failed, Some(zurich()), speed).unwrap_err(),
        Mission::of_plan("plan", None, &plan, Some(zurich()), speed * 2.0).unwrap_err(),
    ];
    for (error, names) in errors.iter().zip([
        "plan: the plan has no datum",
        "differs from the one given",
        "status `Failed` has no flight to export (solver broke)",
        "planned with another speed",
    ]) {
        assert!(
            error.to_string().contains(names),
            "{error} does not say {names:?}"
        );
    }
    // A datum given beside a plan without one places it.
    let mission = Mission::of_plan("plan", None, &plan, Some(zurich()), speed).unwrap();
    assert_eq!(mission, mission_of(&plan_of(&located(worked_example()))));
}

#[test]
fn a_fleet_gives_one_file_per_uav_written_whole() {
    let folder = std::env::temp_dir().join(format!("export-{}", std::process::id()));
    std::fs::create_dir_all(&folder).unwrap();
    let mission = mission_of(&plan_of(&located(worked_example())));
    let of_uav = |uav: &str| Mission {
        uav: Some(uav.to_owned()),
        ..mission.clone()
    };
    let out = folder.join("site.plan");
    let paths = write_missions(
        &out,
        &[of_uav("uav1"), of_uav("uav_2")],
        MissionFormat::QgcPlan,
    )
    .unwrap();
    assert_eq!(
        paths,
        [
            folder.join("site.uav1.plan"),
            folder.join("site.uav_2.plan")
        ]
    );
    for path in &paths {
        let text = std::fs::read_to_string(path).unwrap();
        assert_eq!(
            text,
            MissionFormat::QgcPlan.render(&of_uav(if path.ends_with("site.uav1.plan") {
                "uav1"
            } else {
                "uav_2"
            }))
        );
    }
    let refused = write_missions(&out, &[of_uav("../x")], MissionFormat::Kml).unwrap_err();
    assert!(refused.to_string().contains("\"../x\""), "{refused}");
    let missing = folder.join("no such folder").join("site.kml");
    assert!(write_missions(&missing, std::slice::from_ref(&mission), MissionFormat::Kml).is_err());
    let names: Vec<_> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    std::fs::remove_dir_all(&folder).unwrap();
}

#[test]
fn plan_files_are_read_as_a_single_plan_or_a_fleet() {
    let plan = plan_of(&located(worked_example()));
    let text = serde_json::to_string(&plan).unwrap();
    assert_eq!(
        PlanFile::from_json_str(&text).unwrap(),
        PlanFile::Single(plan)
    );
    let error = PlanFile::from_json_str(r#"{"plans": [{"uav": 3}]}"#).unwrap_err();
    assert!(
        error.to_string().starts_with("not a plan: plans[0]"),
        "{error}"
    );
}
