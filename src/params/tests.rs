use super::*;

fn parse(text: &str) -> Result<Params, ParamsError> {
    Params::from_yaml_str(text, Path::new("test.yaml"))
}

#[test]
fn shipped_config_equals_built_in_defaults() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/uav_aoi_planner.yaml");
    let shipped = Params::from_yaml_file(&path).unwrap();
    // The file names the full build's default; a build without `learned` defaults to `ls`.
    assert_eq!(shipped.planner.strategy, Strategy::Reconstruct);
    let expected = Params {
        planner: PlannerParams {
            strategy: shipped.planner.strategy,
            ..PlannerParams::default()
        },
        ..Params::default()
    };
    assert_eq!(shipped, expected);
    assert_eq!(
        Params::default().planner.strategy.is_learned(),
        cfg!(feature = "learned")
    );
}

#[test]
fn a_datum_is_all_three_parameters_or_none() {
    assert_eq!(Params::default().datum().unwrap(), None);
    let section = |body: &str| format!("uav_aoi_planner:\n  ros__parameters:\n{body}");
    let located = parse(&section(
        "    datum_latitude_deg: 47.5\n    datum_longitude_deg: 8.25\n    datum_altitude_m: 400\n    geodesy: px4-aeqd\n    export_formats: [qgc-plan, kml]\n",
    ))
    .unwrap();
    assert_eq!(
        located.datum().unwrap(),
        Some(Datum::new(47.5, 8.25, 400.0, Geodesy::Px4Aeqd).unwrap())
    );
    assert_eq!(
        located.node.export_formats,
        [MissionFormat::QgcPlan, MissionFormat::Kml]
    );
    // NaN, as ROS 2 users give "none", arrives as JSON null.
    let unset = located
        .with_value("datum_latitude_deg", serde_json::json!(f64::NAN))
        .unwrap_err();
    assert!(
        unset.to_string().contains("give all three datum_*"),
        "{unset}"
    );
    let cleared = parse(&section("    datum_latitude_deg: .nan\n")).unwrap();
    assert_eq!(cleared.datum().unwrap(), None);
    for (body, names) in [
        ("    datum_latitude_deg: 47.5\n", "give all three datum_*"),
        (
            "    datum_latitude_deg: 95\n    datum_longitude_deg: 8\n    datum_altitude_m: 0\n",
            "parameters datum_*: datum: latitude_deg = 95",
        ),
        ("    geodesy: utm\n", "geodesy: unknown variant `utm`"),
        ("    export_formats: [kml]\n", "mission files need a datum"),
        (
            "    export_formats: [svg]\n",
            "export_formats[0]: unknown variant `svg`",
        ),
    ] {
        let error = parse(&section(body)).unwrap_err().to_string();
        assert!(error.contains(names), "{error:?} does not name {names:?}");
    }
}

#[test]
fn wildcard_section_and_partial_keys() {
    let params = parse("/**:\n  ros__parameters:\n    speed_mps: 20.0\n").unwrap();
    assert_eq!(params.model.speed_mps, 20.0);
    assert_eq!(params.model.height_m, 100.0);
}

#[test]
fn unknown_key_is_named() {
    let err = parse("uav_aoi_planner:\n  ros__parameters:\n    spead_mps: 20.0\n").unwrap_err();
    assert!(err.to_string().contains("spead_mps"), "{err}");
}

#[test]
fn wrong_type_is_named() {
    let err = parse("uav_aoi_planner:\n  ros__parameters:\n    speed_mps: fast\n").unwrap_err();
    assert!(err.to_string().contains("speed_mps"), "{err}");
}

#[test]
fn impossible_values_are_named() {
    for (key, value) in [
        ("speed_mps", "0.0"),
        ("bandwidth_hz", "-1.0"),
        ("grid_cells_per_side", "7"),
        ("sa_cooling", "1.5"),
        ("strategy", "magic"),
    ] {
        let text = format!("uav_aoi_planner:\n  ros__parameters:\n    {key}: {value}\n");
        let err = parse(&text).unwrap_err();
        assert!(err.to_string().contains(key), "{key}: {err}");
    }
}

#[test]
fn fleet_names_must_be_distinct_ros_name_tokens() {
    let fleet = |names: &[&str]| {
        let value = serde_json::json!(names);
        Params::default().with_value("fleet", value)
    };
    assert_eq!(
        fleet(&["uav1", "uav_2"]).unwrap().node.fleet,
        ["uav1", "uav_2"]
    );
    for (names, reason) in [
        (&["uav1", "uav1"][..], "twice"),
        (&["1uav"][..], "name token"),
        (&["uav/1"][..], "name token"),
        (&[""][..], "name token"),
    ] {
        let err = fleet(names).unwrap_err().to_string();
        assert!(
            err.contains("fleet") && err.contains(reason),
            "{names:?}: {err}"
        );
    }
    let many: Vec<String> = (0..=limits::MAX_FLEET_UAVS)
        .map(|k| format!("uav{k}"))
        .collect();
    let err = Params::default()
        .with_value("fleet", serde_json::json!(many))
        .unwrap_err();
    assert!(err.to_string().contains("at most 64"), "{err}");
}

#[test]
fn fleet_bases_give_x_and_y_per_uav_in_the_map() {
    let fleet = Params::default()
        .with_value("fleet", serde_json::json!(["a", "b"]))
        .unwrap();
    let based = fleet
        .with_value("fleet_bases_m", serde_json::json!([1.0, 2.0, -3.0, 4.5]))
        .unwrap();
    assert_eq!(based.fleet_base(0), Some((1.0, 2.0)));
    assert_eq!(based.fleet_base(1), Some((-3.0, 4.5)));
    assert_eq!(based.fleet_base(2), None);
    assert_eq!(fleet.fleet_base(0), None, "empty: the start");
    let far = 2.0 * fleet.model.map_extent_m;
    for (bases, reason) in [
        (serde_json::json!([1.0, 2.0]), "for each UAV"),
        (
            serde_json::json!([1.0, 2.0, 3.0, far]),
            "within map_extent_m",
        ),
        (serde_json::json!([1.0, 2.0, 3.0, "x"]), "fleet_bases_m"),
    ] {
        let err = fleet.with_value("fleet_bases_m", bases).unwrap_err();
        let err = err.to_string();
        assert!(
            err.contains("fleet_bases_m") && err.contains(reason),
            "{err}"
        );
    }
}

#[test]
fn overlays_and_single_values() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.yaml");
    std::fs::write(&path, "planner_3:\n  ros__parameters:\n    seed: 9\n").unwrap();
    let base = Params {
        model: ModelParams {
            speed_mps: 20.0,
            ..ModelParams::default()
        },
        ..Params::default()
    };
    let overlaid = base.overlay_yaml_file(&path, &["planner_3"]).unwrap();
    assert_eq!((overlaid.planner.seed, overlaid.model.speed_mps), (9, 20.0));
    let set = overlaid
        .with_value("speed_mps", serde_json::json!(12))
        .unwrap();
    assert_eq!(set.model.speed_mps, 12.0);
    for (key, value) in [
        ("speed_mps", serde_json::json!(-1.0)),
        ("nope", serde_json::json!(1)),
    ] {
        let err = overlaid.with_value(key, value).unwrap_err();
        assert!(err.to_string().contains(key), "{err}");
    }
    let default_name = Strategy::DEFAULT.name();
    assert_eq!(
        base.to_json_map()["strategy"],
        serde_json::json!(default_name)
    );
}

#[test]
fn missing_section_is_an_error() {
    let err = parse("other_node:\n  ros__parameters: {}\n").unwrap_err();
    assert!(matches!(err, ParamsError::MissingSection { .. }), "{err}");
}

#[test]
fn the_groups_are_one_flat_set_of_names_each_in_one_group() {
    let flat = Params::default().to_json_map();
    let groups = [
        names_of(&ModelParams::default()),
        names_of(&PlannerParams::default()),
        names_of(&NodeParams::default()),
    ];
    assert_eq!(groups.iter().map(|g| g.len()).sum::<usize>(), flat.len());
    assert!(flat
        .keys()
        .all(|key| groups.iter().filter(|g| g.contains(key)).count() == 1));
    // A value of each group survives JSON, as recordings and the durable state keep them.
    let params = Params::default()
        .with_value("speed_mps", serde_json::json!(12.5))
        .and_then(|p| p.with_value("strategy", serde_json::json!("ils")))
        .and_then(|p| p.with_value("replan_debounce_ms", serde_json::json!(50)))
        .unwrap();
    assert_eq!(params.model.speed_mps, 12.5);
    assert_eq!(params.planner.strategy, Strategy::IteratedLocalSearch);
    assert_eq!(params.node.replan_debounce_ms, 50);
    let text = serde_json::to_string(&params).unwrap();
    assert_eq!(serde_json::from_str::<Params>(&text).unwrap(), params);
    let unknown = serde_json::from_str::<Params>(r#"{"spede_mps": 3}"#).unwrap_err();
    assert!(
        unknown
            .to_string()
            .contains("unknown parameter `spede_mps`"),
        "{unknown}"
    );
    let wrong = Params::default().with_value("replan_debounce_ms", serde_json::json!("soon"));
    let wrong = wrong.unwrap_err().to_string();
    assert!(wrong.contains("replan_debounce_ms"), "{wrong}");
}
