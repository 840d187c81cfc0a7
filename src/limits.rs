//! Every bound on what the planner accepts, in one place.
//!
//! Inputs arrive from files, the command line, `ros2 param set` and any DDS peer. Each bound
//! here keeps the physical model's numbers finite (a cluster at x = 1e200 m overflows every time
//! and AoI to infinity) or keeps one request from exhausting memory or time. `Params::validate`,
//! `Instance::validate_extent` and the node's cluster set enforce them; `docs/NODE.md` lists them.

/// Default half-width of the map: positions must satisfy |x|, |y| <= `map_extent_m` (m).
pub const DEFAULT_MAP_EXTENT_M: f64 = 1.0e6;
/// The largest `map_extent_m` (m): with 1e7 m and the other bounds, AoI stays far below 1e300 s.
pub const MAX_MAP_EXTENT_M: f64 = 1.0e7;

/// The largest node count a cluster may report; far beyond any real cluster, small enough that
/// packet weights stay exact in f64.
pub const MAX_NODE_COUNT: u32 = 1_000_000;

/// The largest age a packet on board may report (s): about 32 years, far beyond any flight,
/// small enough that `B * age` stays finite.
pub(crate) const MAX_AGE_ON_BOARD_S: f64 = 1.0e9;

/// The largest energy budget a UAV may report (J): about 280 MWh, beyond any battery, small
/// enough that every margin stays finite. A NaN budget is refused like any other bad value.
pub const MAX_ENERGY_BUDGET_J: f64 = 1.0e12;

/// With at most this many cells per side every cell meets the disk, so each cluster has exactly
/// `cells^2` candidates (the corner cell's inner corner lies at sqrt(2) (1 - 2/L) R < R).
pub(crate) const MAX_GRID_CELLS_PER_SIDE: u32 = 6;
/// The largest `exact_max_clusters`: the exact DP needs 2^M M K states.
pub const MAX_EXACT_CLUSTERS: u32 = 20;

/// The inclusive range of every numeric parameter: wide enough for any real UAV and network,
/// narrow enough that the model's times, energies and AoI stay finite for every instance the
/// map allows (the property tests in `tests/robustness.rs` plan with values drawn from them).
/// `start_x_m` / `start_y_m` are bounded by `map_extent_m` instead.
pub const PARAMETER_RANGES: [(&str, f64, f64); 58] = [
    ("height_m", 1.0, 1.0e5),
    ("map_extent_m", 1.0, MAX_MAP_EXTENT_M),
    ("los_a", 1.0e-3, 1.0e3),
    ("los_b", 1.0e-3, 1.0e2),
    ("ch_tx_power_w", 1.0e-9, 1.0e6),
    ("snr_threshold_db", -50.0, 100.0),
    ("excess_loss_los_db", 0.0, 300.0),
    ("excess_loss_nlos_db", 0.0, 300.0),
    ("noise_power_dbm", -300.0, 100.0),
    ("carrier_frequency_hz", 1.0e3, 1.0e12),
    ("bandwidth_hz", 1.0, 1.0e12),
    ("speed_of_light_mps", 1.0e3, 1.0e10),
    ("packet_size_bit", 1.0, 1.0e12),
    ("node_collection_time_s", 0.0, 3.6e3),
    ("grid_cells_per_side", 1.0, MAX_GRID_CELLS_PER_SIDE as f64),
    ("speed_mps", 0.01, 1.0e3),
    ("comm_power_w", 0.0, 1.0e6),
    ("blade_profile_power_w", 0.0, 1.0e6),
    ("induced_power_w", 0.0, 1.0e6),
    ("rotor_tip_speed_mps", 1.0, 1.0e4),
    ("mean_induced_velocity_mps", 1.0e-6, 1.0e3),
    ("fuselage_drag_ratio", 0.0, 1.0e2),
    ("air_density_kg_per_m3", 1.0e-3, 1.0e3),
    ("rotor_solidity", 0.0, 10.0),
    ("rotor_disk_area_m2", 0.0, 1.0e4),
    ("astar_weight", 1.0, 1.0e6),
    ("exact_max_clusters", 0.0, MAX_EXACT_CLUSTERS as f64),
    ("ga_population", 0.0, 1.0e5),
    ("ga_iterations", 1.0, 1.0e8),
    ("sa_initial_temperature", 1.0e-9, 1.0e12),
    ("sa_iterations", 1.0, 1.0e8),
    ("ls_time_limit_s", 1.0e-3, MAX_TIME_LIMIT_S),
    ("ils_kicks", 0.0, 1.0e8),
    ("rc_finish_kicks", 0.0, 1.0e8),
    ("ils_chains", 1.0, 256.0),
    ("sampling_width", 1.0, 65_536.0),
    ("beam_width", 1.0, 8_192.0),
    ("rc_replans", 0.0, 1.0e7),
    ("rc_max_stall", 1.0, 1.0e6),
    ("rc_segment_clusters", 2.0, 1_000.0),
    ("rc_samples", 1.0, 4_096.0),
    ("rc_kicks", 1.0, 4_096.0),
    ("rc_exact_max_clusters", 0.0, MAX_EXACT_CLUSTERS as f64),
    ("planning_threads", 0.0, 1_024.0),
    ("budget_exact_max_clusters", 0.0, 12.0),
    ("replan_debounce_ms", 0.0, 6.0e4),
    ("replan_period_s", 0.0, 86_400.0),
    ("anytime_checkpoints", 0.0, 64.0),
    ("fleet_state_timeout_s", 0.0, 86_400.0),
    ("battery_capacity_j", 0.0, MAX_ENERGY_BUDGET_J),
    ("battery_reserve_fraction", 0.0, 0.99),
    ("battery_replan_fraction", 0.0, 1.0),
    ("state_max_age_s", 0.0, 3.2e7),
    ("state_position_period_s", 0.0, 3_600.0),
    ("px4_acceptance_radius_m", 0.1, 100.0),
    ("max_clusters", 1.0, 1.0e5),
    ("log_max_file_mib", 1.0, 1_048_576.0),
    ("ls_max_stall", 0.0, u32::MAX as f64),
];

/// The most UAVs one fleet node plans for (each adds four topics).
pub(crate) const MAX_FLEET_UAVS: usize = 64;

/// The longest wall-clock limit of the local search (s); `Duration` holds it without overflow.
pub(crate) const MAX_TIME_LIMIT_S: f64 = 3_600.0;

/// The range of parameter `key` in `PARAMETER_RANGES`.
pub fn parameter_range(key: &str) -> Option<(f64, f64)> {
    PARAMETER_RANGES
        .iter()
        .find(|(name, ..)| *name == key)
        .map(|&(_, min, max)| (min, max))
}
