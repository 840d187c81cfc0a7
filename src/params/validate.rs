//! `Params::validate`: every value checked for physical sense, each error naming its key.

use super::*;

impl Params {
    /// Checks every value for physical sense; the error names the first offending key.
    // Long because it lists every parameter's check, in the struct's order, so that a new
    // parameter's check is found where its neighbours' are.
    pub fn validate(&self) -> Result<(), ParamsError> {
        self.datum()?;
        if !self.node.export_formats.is_empty() && self.datum()?.is_none() {
            return Err(ParamsError::Invalid {
                key: "export_formats",
                value: format!("{:?}", self.node.export_formats),
                reason: "mission files need a datum: set datum_latitude_deg, \
                         datum_longitude_deg and datum_altitude_m",
            });
        }
        // Every numeric parameter's range (`limits::PARAMETER_RANGES`, checked below) also
        // says whether it must be positive or non-negative.
        let finite = [
            ("start_x_m", self.node.start_x_m),
            ("start_y_m", self.node.start_y_m),
            ("snr_threshold_db", self.model.snr_threshold_db),
            ("noise_power_dbm", self.model.noise_power_dbm),
        ];
        for (key, value) in finite {
            check(key, value, value.is_finite(), "must be finite")?;
        }
        let probabilities = [
            ("ga_crossover_rate", self.planner.ga_crossover_rate),
            ("ga_mutation_rate", self.planner.ga_mutation_rate),
        ];
        for (key, value) in probabilities {
            check(
                key,
                value,
                (0.0..=1.0).contains(&value),
                "must lie in [0, 1]",
            )?;
        }
        check(
            "sa_cooling",
            self.planner.sa_cooling,
            self.planner.sa_cooling > 0.0 && self.planner.sa_cooling < 1.0,
            "must lie in (0, 1)",
        )?;
        check(
            "astar_weight",
            self.planner.astar_weight,
            self.planner.astar_weight >= 1.0,
            "must be >= 1 (w < 1 only slows the search down)",
        )?;
        let cells = self.model.grid_cells_per_side;
        check(
            "grid_cells_per_side",
            cells,
            (1..=limits::MAX_GRID_CELLS_PER_SIDE).contains(&cells),
            "must lie in 1..=6 (from 7 on, corner cells miss the disk)",
        )?;
        check(
            "exact_max_clusters",
            self.planner.exact_max_clusters,
            self.planner.exact_max_clusters <= limits::MAX_EXACT_CLUSTERS,
            "must be <= 20 (the exact DP needs 2^M M K states)",
        )?;
        // Bounds that keep the model's numbers finite and a request's cost bounded.
        let values = self.to_json_map();
        for &(key, min, max) in &limits::PARAMETER_RANGES {
            let value = values.get(key).and_then(serde_json::Value::as_f64);
            let value = value.unwrap_or(f64::NAN);
            if !(min..=max).contains(&value) {
                return Err(ParamsError::OutOfRange {
                    key,
                    value,
                    min,
                    max,
                });
            }
        }
        for (key, value) in [
            ("start_x_m", self.node.start_x_m),
            ("start_y_m", self.node.start_y_m),
        ] {
            if value.abs() > self.model.map_extent_m {
                return Err(ParamsError::OutOfRange {
                    key,
                    value,
                    min: -self.model.map_extent_m,
                    max: self.model.map_extent_m,
                });
            }
        }
        check(
            "px4_bridge",
            format!("{:?}", self.node.px4_bridge),
            self.node.px4_bridge == Px4Bridge::Off || cfg!(feature = "px4"),
            "needs a build with the px4 feature",
        )?;
        check(
            "policy_device",
            "\"gpu\"",
            self.planner.policy_device == PolicyDevice::Cpu || cfg!(feature = "gpu"),
            "`gpu` needs a build with --features gpu",
        )?;
        for (key, value) in [
            ("frame_id", &self.node.frame_id),
            ("log_dir", &self.node.log_dir),
        ] {
            check(
                key,
                format!("{value:?}"),
                !value.is_empty(),
                "must not be empty",
            )?;
        }
        check_fleet(&self.node.fleet)?;
        check_fleet_bases(
            &self.node.fleet_bases_m,
            self.node.fleet.len(),
            self.model.map_extent_m,
        )
    }
}

/// `fleet_bases_m`: none, or an x and a y per UAV, each finite and in the map.
fn check_fleet_bases(bases: &[f64], uavs: usize, map_extent_m: f64) -> Result<(), ParamsError> {
    let shown = || format!("{bases:?}");
    check(
        "fleet_bases_m",
        shown(),
        bases.is_empty() || bases.len() == 2 * uavs,
        "must be empty (every UAV lands at start_x_m, start_y_m) or give x, y for each UAV \
         of `fleet`, in order",
    )?;
    check(
        "fleet_bases_m",
        shown(),
        bases
            .iter()
            .all(|v| v.is_finite() && v.abs() <= map_extent_m),
        "every coordinate must be finite and within map_extent_m",
    )
}

/// Fleet names become namespaces (`/<name>/plan`): each a ROS name token, none twice.
fn check_fleet(fleet: &[String]) -> Result<(), ParamsError> {
    let shown = || format!("{fleet:?}");
    check(
        "fleet",
        shown(),
        fleet.len() <= limits::MAX_FLEET_UAVS,
        "lists more UAVs than one node plans for (at most 64)",
    )?;
    for (k, name) in fleet.iter().enumerate() {
        let mut chars = name.chars();
        let token = chars.next().is_some_and(|c| c.is_ascii_alphabetic())
            && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
        check(
            "fleet",
            shown(),
            token,
            "every UAV name must be a ROS name token: a letter, then letters, digits or `_`",
        )?;
        check(
            "fleet",
            shown(),
            !fleet[..k].contains(name),
            "names a UAV twice",
        )?;
    }
    Ok(())
}

fn check(
    key: &'static str,
    value: impl std::fmt::Display,
    ok: bool,
    reason: &'static str,
) -> Result<(), ParamsError> {
    if ok {
        Ok(())
    } else {
        Err(ParamsError::Invalid {
            key,
            value: value.to_string(),
            reason,
        })
    }
}
