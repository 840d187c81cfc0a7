//! The three groups of parameters, by who reads them, each with its defaults (the paper's
//! Table I): `ModelParams`, `PlannerParams`, `NodeParams`.

use serde::{Deserialize, Serialize};

use super::*;

/// The physical model (spec, eqs. 1-12): the scene, the channel, data collection, the UAV
/// and its energy. Every plan depends on these.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelParams {
    // --- Scene ---
    /// Flight height H of the UAV above ground (m).
    pub height_m: f64,
    /// Half-width of the map: every position (base, heads, UAV) must satisfy |x|, |y| <= this (m).
    pub map_extent_m: f64,
    // --- Channel (eqs. 1-5) ---
    /// Environment constant a (beta) of the Al-Hourani LoS model.
    pub los_a: f64,
    /// Environment constant b (beta~) of the Al-Hourani LoS model.
    pub los_b: f64,
    /// Transmit power P_CH of a cluster head (W).
    pub ch_tx_power_w: f64,
    /// SNR threshold gamma_th the hover point must meet (dB).
    pub snr_threshold_db: f64,
    /// Excess path loss xi_LoS of a line-of-sight link (dB).
    pub excess_loss_los_db: f64,
    /// Excess path loss xi_NLoS of a non-line-of-sight link (dB).
    pub excess_loss_nlos_db: f64,
    /// Noise power sigma^2 at the UAV receiver (dBm).
    pub noise_power_dbm: f64,
    /// Carrier frequency f_c (Hz).
    pub carrier_frequency_hz: f64,
    /// Channel bandwidth B (Hz).
    pub bandwidth_hz: f64,
    /// Speed of light c (m/s).
    pub speed_of_light_mps: f64,
    // --- Data collection ---
    /// Size L_data of one sensor node's packet (bit).
    pub packet_size_bit: f64,
    /// Time tau for a cluster head to gather one node's packet (s).
    pub node_collection_time_s: f64,
    /// L_sub: the disk's bounding square is cut into L_sub x L_sub cells, one candidate each.
    pub grid_cells_per_side: u32,
    // --- UAV and energy (eqs. 6-12) ---
    /// Horizontal flight speed v_UAV (m/s).
    pub speed_mps: f64,
    /// Communication power P_com of the UAV receiver (W).
    pub comm_power_w: f64,
    /// Blade profile power P0 in hover (W).
    pub blade_profile_power_w: f64,
    /// Induced power P1 in hover (W).
    pub induced_power_w: f64,
    /// Rotor blade tip speed U_tip (m/s).
    pub rotor_tip_speed_mps: f64,
    /// Mean rotor induced velocity in hover v0 (m/s).
    pub mean_induced_velocity_mps: f64,
    /// Fuselage drag ratio d0 (dimensionless).
    pub fuselage_drag_ratio: f64,
    /// Air density rho (kg/m^3).
    pub air_density_kg_per_m3: f64,
    /// Rotor solidity s0 (dimensionless).
    pub rotor_solidity: f64,
    /// Rotor disk area delta (m^2).
    pub rotor_disk_area_m2: f64,
}

impl Default for ModelParams {
    fn default() -> Self {
        Self {
            height_m: 100.0,
            map_extent_m: limits::DEFAULT_MAP_EXTENT_M,
            los_a: 12.08,
            los_b: 0.11,
            ch_tx_power_w: 0.1,
            snr_threshold_db: 20.0,
            excess_loss_los_db: 1.0,
            excess_loss_nlos_db: 20.0,
            noise_power_dbm: -110.0,
            carrier_frequency_hz: 2e9,
            bandwidth_hz: 1e6,
            speed_of_light_mps: 3e8,
            packet_size_bit: 5e6,
            node_collection_time_s: 0.1,
            grid_cells_per_side: 5,
            speed_mps: 15.0,
            comm_power_w: 0.1,
            blade_profile_power_w: 99.66,
            induced_power_w: 120.16,
            rotor_tip_speed_mps: 120.0,
            mean_induced_velocity_mps: 0.002,
            fuselage_drag_ratio: 0.48,
            air_density_kg_per_m3: 1.225,
            rotor_solidity: 0.0001,
            rotor_disk_area_m2: 0.5,
        }
    }
}

/// How plans are made: the strategy, its knobs, its models and threads. Every plan depends on
/// these.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerParams {
    // --- Planning ---
    /// Planning strategy, by name (`ls`, `sampling`, ...).
    pub strategy: Strategy,
    /// Seed of every random choice the strategy makes.
    pub seed: u64,
    /// How hover points are chosen for a visiting order: `astar` (the paper's weighted A*) or
    /// `dp` (the exact layered dynamic programme).
    pub hover_selection: HoverSelectionKind,
    /// Weight w of weighted A* (f = g + w h); 1 is optimal, larger is greedier.
    pub astar_weight: f64,
    /// Largest M the `exact` strategy accepts (its memory grows as 2^M M K).
    pub exact_max_clusters: u32,
    /// Under an energy budget that binds, every strategy plans instances of at most this many
    /// clusters with the exact budgeted programme (0.2 s at M = 10); 0: always the strategy,
    /// fitted to the budget (`solvers::budget`).
    pub budget_exact_max_clusters: u32,
    /// Genetic algorithm population; 0 means the paper's choice, the number of candidate points.
    pub ga_population: u32,
    /// Genetic algorithm generations.
    pub ga_iterations: u32,
    /// Genetic algorithm crossover probability.
    pub ga_crossover_rate: f64,
    /// Genetic algorithm mutation probability.
    pub ga_mutation_rate: f64,
    /// Simulated annealing initial temperature (s of total AoI).
    pub sa_initial_temperature: f64,
    /// Simulated annealing cooling factor per iteration.
    pub sa_cooling: f64,
    /// Simulated annealing iterations.
    pub sa_iterations: u32,
    /// Local search wall-clock limit (s).
    pub ls_time_limit_s: f64,
    /// Local search stops after this many perturbations in a row that found nothing better.
    pub ls_max_stall: u32,
    /// `ils`: kicks per plan, shared by its chains (its iteration budget).
    pub ils_kicks: u32,
    /// `ils`: searches side by side, meeting after each epoch (the plan depends on this, never
    /// on the cores).
    pub ils_chains: u32,
    /// Tours that `sampling`, `sampling-ls` and `ptr-sampling` draw from their network (W).
    pub sampling_width: u32,
    /// Beams that `beam` keeps (W).
    pub beam_width: u32,
    /// Stretches `reconstruct` re-plans per plan (its iteration budget, shared by its searches;
    /// a fleet plan divides it among its UAVs by their share of the clusters).
    pub rc_replans: u32,
    /// A `reconstruct` search ends after this many rounds in a row without a new best tour.
    pub rc_max_stall: u32,
    /// Visits per stretch that `reconstruct` re-plans.
    pub rc_segment_clusters: u32,
    /// Orders `reconstruct` samples per stretch and round.
    pub rc_samples: u32,
    /// Kicks of the best tour each time a `reconstruct` search is stuck.
    pub rc_kicks: u32,
    /// What proposes `reconstruct`'s stretches: `network`, or `random` (the ablation).
    pub rc_proposals: ReconstructionProposals,
    /// `reconstruct` plans instances of at most this many clusters with the exact programme,
    /// which is optimal and faster than the search there; 0: always the network.
    pub rc_exact_max_clusters: u32,
    /// `reconstruct`: kicks of the `ils` search that finishes the rounds' best tour.
    pub rc_finish_kicks: u32,
    /// Folder of a trained transformer (`policy.json` + `policy.bpk`) for every size; empty: the
    /// shipped models (`greedy`, `sampling`, `beam`, `sampling-ls`: one for up to 23 clusters,
    /// one for 24-60, one for larger instances, with local decoding for `sampling` and
    /// `sampling-ls`; `reconstruct`: its own).
    pub model_path: String,
    /// Folder of a trained pointer network for `ptr-greedy` / `ptr-sampling`; empty: the shipped
    /// model.
    pub pointer_model_path: String,
    /// Where the networks run: `cpu` (the transformer in its CPU form, `policy::cpu`; the
    /// pointer network on burn), or `gpu` in builds with the `gpu` feature (burn, wgpu).
    pub policy_device: PolicyDevice,
    /// Threads one plan uses at most (a fleet plan's UAVs share them); 0: every core the
    /// process is given. A plan is the same for every count (`parallel`); only its time changes.
    pub planning_threads: u32,
    /// Anytime plans: the node publishes a first plan at once and then each better one the
    /// search finds, at up to this many checkpoints of its iteration budget (`reconstruct`;
    /// other strategies publish only their final plan), each flagged `improving` in `Plan`;
    /// the final plan follows, and a new job stops the search. 0: only final plans.
    pub anytime_checkpoints: u32,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            strategy: Strategy::DEFAULT,
            seed: 0,
            hover_selection: HoverSelectionKind::Astar,
            astar_weight: 1.0,
            exact_max_clusters: 13,
            budget_exact_max_clusters: 10,
            ga_population: 0,
            ga_iterations: 10_000,
            ga_crossover_rate: 0.1,
            ga_mutation_rate: 0.8,
            sa_initial_temperature: 100.0,
            sa_cooling: 0.99,
            sa_iterations: 1000,
            ls_time_limit_s: 1.0,
            ls_max_stall: 300,
            ils_kicks: 2500,
            ils_chains: 2,
            sampling_width: 1280,
            beam_width: 100,
            rc_replans: 300,
            rc_max_stall: 30,
            rc_segment_clusters: 20,
            rc_samples: 8,
            rc_kicks: 12,
            rc_proposals: ReconstructionProposals::Network,
            rc_exact_max_clusters: 10,
            rc_finish_kicks: 600,
            model_path: String::new(),
            pointer_model_path: String::new(),
            policy_device: PolicyDevice::Cpu,
            planning_threads: 0,
            anytime_checkpoints: 8,
        }
    }
}

/// What only the node reads (and the CLI, where it builds an instance: the start): frames and
/// the datum, timers, recording, durable state, the fleet roster, batteries, the PX4 bridge and
/// mission export. No plan depends on these beyond what reaches it through the instance, so
/// a change of one rebuilds no planner and loads no model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NodeParams {
    // --- The base, where the instances the node and the CLI build start and end ---
    /// Base station / start and end point, x in the map frame (m).
    pub start_x_m: f64,
    /// Base station / start and end point, y in the map frame (m).
    pub start_y_m: f64,
    // --- ROS 2 node ---
    /// Frame of cluster reports and plans (reports with an empty frame_id are taken as in it).
    pub frame_id: String,
    /// The datum: where `frame_id`'s origin lies on the ground, latitude (degrees, WGS-84);
    /// with `datum_longitude_deg` and `datum_altitude_m`, all three or none (NaN in ROS 2, `.nan`
    /// or `null` in the file, is none). With a datum,
    /// plans carry latitude/longitude and reports may give theirs (frame_id `wgs84`).
    pub datum_latitude_deg: Option<f64>,
    /// The datum's longitude (degrees, WGS-84); NaN: none.
    pub datum_longitude_deg: Option<f64>,
    /// The datum's altitude above mean sea level (m); NaN: none. The UAV flies at it plus H.
    pub datum_altitude_m: Option<f64>,
    /// The map frame's projection: `wgs84-enu` (the WGS-84 tangent plane at the datum) or
    /// `px4-aeqd` (PX4's local frame with the datum as its origin).
    pub geodesy: Geodesy,
    /// Mission files the node writes beside its recording for every final plan (`qgc-plan`,
    /// `mavlink-wpl`, `geojson`, `kml`); needs a datum. Empty: none.
    pub export_formats: Vec<MissionFormat>,
    /// After a change of the cluster set, wait this long for more reports before planning (ms).
    pub replan_debounce_ms: u64,
    /// While a UAV reports its state: replan from a state that only moved on (same clusters
    /// collected) once this long has passed since the last plan (s); 0: only when the set of
    /// collected clusters or of clusters changes.
    pub replan_period_s: f64,
    /// The most clusters the node keeps; reports of further new clusters are dropped, so that
    /// a flood of ids cannot exhaust memory.
    pub max_clusters: u32,
    /// Whether the node, a managed (lifecycle) node, configures and activates itself at
    /// start-up; false: it starts unconfigured and waits for `~/change_state` (as Nav2's
    /// `lifecycle_manager` drives its nodes).
    pub autostart: bool,
    /// Whether the node records its inputs and outputs to MCAP.
    pub log_enabled: bool,
    /// Folder that receives one MCAP recording folder per run.
    pub log_dir: String,
    /// A recording starts a new MCAP file when the current one reaches this size (MiB).
    pub log_max_file_mib: u64,
    /// The ROS 2 distribution whose `visualization_msgs/Marker` layout `plan_markers` uses.
    pub ros_distro: RosDistro,
    /// Whether the node keeps a durable world state, so that a restart goes on where it stopped.
    pub state_enabled: bool,
    /// Folder of the node's durable world state (`<namespace>.<node>.state`, rewritten as it
    /// accepts reports and states); empty: `log_dir`.
    pub state_dir: String,
    /// Whether a starting node restores the world state a previous run of it left.
    pub state_restore: bool,
    /// A world state older than this is not restored (s): an old mission is not resumed by
    /// surprise.
    pub state_max_age_s: f64,
    /// A UAV or battery state that only moved on (no cluster collected) is written to the world
    /// state at most this often (s), so a 100 Hz state stream does not write and sync the file
    /// 100 times a second; what a restart needs at once (reports, collected clusters,
    /// parameters, `plan_seq`) is written at once. 0: every state at once.
    pub state_position_period_s: f64,
    // --- Fleet (node only; the CLI reads a fleet from the instance's `uavs`) ---
    /// The UAVs one node plans for, by name: each reports on `/<name>/uav_state` and gets its
    /// share on `/<name>/plan`. Empty: one UAV, the node's own namespace. Fixed at start-up.
    pub fleet: Vec<String>,
    /// Where each fleet UAV lands, in `fleet`'s order: x0, y0, x1, y1, ... in the map frame
    /// (m). Empty: every UAV lands at `start_x_m`, `start_y_m`.
    pub fleet_bases_m: Vec<f64>,
    /// A fleet UAV whose `uav_state` has not arrived for this long is left out of the next plan
    /// and its clusters go to the others, until its state arrives again (s); 0: never.
    pub fleet_state_timeout_s: f64,
    // --- Battery (node only; the CLI reads budgets from the instance) ---
    /// The usable energy of a full battery (J); 0: no limit, plans ignore energy. Every UAV of
    /// a fleet has this battery.
    pub battery_capacity_j: f64,
    /// The share of `battery_capacity_j` kept back on landing: a plan's budget is the energy
    /// remaining less this reserve.
    pub battery_reserve_fraction: f64,
    /// A UAV's newest energy replans once it differs from the energy of the last plan by this
    /// share of `battery_capacity_j`; 0: every report replans.
    pub battery_replan_fraction: f64,
    // --- PX4 bridge (node only) ---
    /// `off`: UAV states come on `uav_state` / `battery_state`; `monitor`: from PX4's
    /// telemetry (`/fmu/out/*`); `offboard`: and the node flies the plan in offboard mode.
    pub px4_bridge: Px4Bridge,
    /// The namespace of PX4's topics (`PX4_UXRCE_DDS_NS`); in fleet mode each UAV's PX4 is in
    /// `<px4_namespace>/<name>`. Empty: `/fmu/...` (fleet: `/<name>/fmu/...`).
    pub px4_namespace: String,
    /// Within this distance of a hover point (3-D, m) the vehicle hovers there: its hover
    /// time counts, and after the planned duration the cluster is collected.
    pub px4_acceptance_radius_m: f64,
}

impl Default for NodeParams {
    fn default() -> Self {
        Self {
            start_x_m: 0.0,
            start_y_m: 0.0,
            frame_id: "map".to_owned(),
            datum_latitude_deg: None,
            datum_longitude_deg: None,
            datum_altitude_m: None,
            geodesy: Geodesy::default(),
            export_formats: Vec::new(),
            replan_debounce_ms: 200,
            replan_period_s: 0.0,
            max_clusters: 1000,
            autostart: true,
            log_enabled: true,
            log_dir: "uav_aoi_logs".to_owned(),
            log_max_file_mib: 256,
            ros_distro: RosDistro::Jazzy,
            state_enabled: true,
            state_dir: String::new(),
            state_restore: true,
            state_max_age_s: 3600.0,
            state_position_period_s: 1.0,
            fleet: Vec::new(),
            fleet_bases_m: Vec::new(),
            fleet_state_timeout_s: 10.0,
            battery_capacity_j: 0.0,
            battery_reserve_fraction: 0.2,
            battery_replan_fraction: 0.02,
            px4_bridge: Px4Bridge::Off,
            px4_namespace: String::new(),
            px4_acceptance_radius_m: 2.0,
        }
    }
}
