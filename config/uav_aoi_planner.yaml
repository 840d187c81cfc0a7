# Parameters of uav_aoi_planner, in ROS 2 parameter-file form. The CLI (`--params-file`) and the
# ROS 2 node (`--ros-args --params-file`) read the same file; every key is optional and the
# values below are the built-in defaults (the paper's Table I). `/**:` may replace the node name.
uav_aoi_planner:
  ros__parameters:
    # --- Scene ---
    height_m: 100.0                 # H, constant flight height (1 .. 1e5)
    start_x_m: 0.0                  # base station / take-off and landing point, map frame
    start_y_m: 0.0
    map_extent_m: 1.0e6             # every position (base, heads) must have |x|, |y| <= this (max 1e7)

    # --- Channel (paper eqs. 1-5) ---
    los_a: 12.08                    # beta, Al-Hourani environment constant a
    los_b: 0.11                     # beta~, Al-Hourani environment constant b
    ch_tx_power_w: 0.1              # P_CH, cluster-head transmit power (0.1 W = 20 dBm)
    snr_threshold_db: 20.0          # gamma_th; sets the hover radius R* (440.56 m here); -50 .. 100
    excess_loss_los_db: 1.0         # xi_LoS
    excess_loss_nlos_db: 20.0       # xi_NLoS
    noise_power_dbm: -110.0         # sigma^2
    carrier_frequency_hz: 2.0e9     # f_c
    bandwidth_hz: 1.0e6             # B
    speed_of_light_mps: 3.0e8       # c

    # --- Data collection ---
    packet_size_bit: 5.0e6          # L_data, one node's packet (5 Mb)
    node_collection_time_s: 0.1     # tau, head gathers one node's packet
    grid_cells_per_side: 5          # L_sub: L_sub^2 candidate hover points per cluster (1..6)

    # --- UAV and energy (paper eqs. 6-12) ---
    speed_mps: 15.0                 # v_UAV (0.01 .. 1000)
    comm_power_w: 0.1               # P_com
    blade_profile_power_w: 99.66    # P0
    induced_power_w: 120.16         # P1
    rotor_tip_speed_mps: 120.0      # U_tip
    mean_induced_velocity_mps: 0.002  # v0 (the paper's value; its induced term is tiny)
    fuselage_drag_ratio: 0.48       # d0
    air_density_kg_per_m3: 1.225    # rho
    rotor_solidity: 0.0001          # s0
    rotor_disk_area_m2: 0.5         # delta

    # --- Planning ---
    strategy: "reconstruct"         # exact | ls | ga | sa | greedy | sampling | beam | sampling-ls | ptr-greedy | ptr-sampling | reconstruct
    seed: 0                         # seeds every random choice of the strategy
    hover_selection: "astar"        # astar (paper's weighted A*) | dp (exact layered DP)
    astar_weight: 1.0               # w in f = g + w h; 1 is optimal, > 1 trades quality for speed
    exact_max_clusters: 13          # exact refuses larger M (memory ~ 2^M M 25 x 10 bytes)
    budget_exact_max_clusters: 10   # under an energy budget that binds, instances of at most this many clusters are planned exactly (0 .. 12; 0 = always the strategy, fitted)
    ga_population: 0                # 0: the number of candidate hover points (paper)
    ga_iterations: 10000            # generations (paper)
    ga_crossover_rate: 0.1          # (paper)
    ga_mutation_rate: 0.8           # (paper)
    sa_initial_temperature: 100.0   # in seconds of total AoI (paper)
    sa_cooling: 0.99                # per iteration (paper)
    sa_iterations: 1000             # (paper)
    ls_time_limit_s: 1.0            # local search wall-clock cap (1e-3 .. 3600)
    ls_max_stall: 300               # local search stops after this many fruitless kicks
    ils_kicks: 2500                 # `ils`: kicks per plan, shared by its chains (0 .. 1e8)
    ils_chains: 2                   # `ils`: searches side by side; the plan depends on this, not on the cores (1 .. 256)
    sampling_width: 1280            # W: tours drawn by `sampling` and `sampling-ls` (1 .. 65536)
    beam_width: 100                 # W: beams kept by `beam` (1 .. 8192)
    rc_replans: 300                 # `reconstruct`: stretches re-planned per plan (shared by its searches; a fleet's UAVs by share), its budget (0 .. 1e7)
    rc_max_stall: 30                # `reconstruct`: a search ends after this many rounds without a new best (1 .. 1e6)
    rc_segment_clusters: 20         # `reconstruct`: visits per re-planned stretch (2 .. 1000)
    rc_samples: 8                   # `reconstruct`: orders sampled per stretch and round (1 .. 4096)
    rc_kicks: 12                    # `reconstruct`: kicks of the best tour each time the search is stuck (1 .. 4096)
    rc_proposals: "network"         # `reconstruct`: network | random (the ablation: no network)
    rc_exact_max_clusters: 10       # `reconstruct`: plans of at most this many clusters are exact (0 .. 20; 0 = always the network)
    rc_finish_kicks: 600            # `reconstruct`: kicks of the `ils` search that finishes its best tour; above 200 clusters it plans with `ils` alone (`ils_kicks`) (0 .. 1e8)
    model_path: ""                  # trained transformer folder (every size); "" = the models shipped in the binary
    pointer_model_path: ""          # trained pointer network folder (ptr-*); "" = the shipped one
    policy_device: "cpu"            # `cpu` (the transformer in its own CPU kernels), or `gpu` in builds with --features gpu
    planning_threads: 0             # threads one plan uses at most, its fleet UAVs together (0 .. 1024; 0 = every core the process is given); plans are the same for every count

    # --- Geography (the CLI's plan takes them too, --datum wins) ---
    datum_latitude_deg: .nan        # the map frame's origin on the ground, WGS-84 latitude (deg); with the next two, all or none; .nan = no datum
    datum_longitude_deg: .nan       # its longitude (deg, WGS-84)
    datum_altitude_m: .nan          # its altitude above mean sea level (m); the UAV flies at this plus height_m
    geodesy: "wgs84-enu"            # the map frame's projection: wgs84-enu (WGS-84 tangent plane) | px4-aeqd (PX4's local frame)
    export_formats: []              # mission files written beside the recording for every final plan: qgc-plan, mavlink-wpl, geojson, kml (needs a datum)

    # --- ROS 2 node (the CLI ignores these) ---
    frame_id: "map"                 # frame of cluster reports and plans; "" in a report means this
    replan_debounce_ms: 200         # gather a burst of reports this long before planning
    replan_period_s: 0.0            # replan from a uav_state that only moved after this long; 0 = off
    anytime_checkpoints: 8          # publish a first plan at once, then each better one at up to this many checkpoints of the search (flagged improving); 0 = final plans only (0 .. 64)
    max_clusters: 1000              # reports of further new clusters are dropped (bounded memory)
    autostart: true                 # a managed node that configures and activates itself; false = starts unconfigured, driven by ~/change_state
    log_enabled: true               # record every input and output to MCAP
    log_dir: "uav_aoi_logs"         # one recording folder per run is created in here
    log_max_file_mib: 256           # start a new MCAP file of the recording at this size
    ros_distro: "jazzy"             # plan_markers layout: jazzy (also iron, kilted) | humble
    state_enabled: true             # keep a durable world state (clusters, UAV states, plan_seq, parameters set at run time)
    state_dir: ""                   # folder of the durable world state (<ns>.<node>.state); "" = log_dir
    state_restore: true             # a starting node restores what its previous run had accepted
    state_max_age_s: 3600.0         # a world state older than this is not restored
    state_position_period_s: 1.0    # write a state that only moved at most this often (s); reports, collected clusters, parameters, plan_seq at once; 0 = every state at once

    # --- Fleet (node only) ---
    fleet: []                       # UAV names, e.g. ["uav1", "uav2"]: plan /<name>/plan for each from /<name>/uav_state; [] = one UAV
    fleet_bases_m: []               # landing point of each fleet UAV: [x0, y0, x1, y1, ...]; [] = all at start_x_m, start_y_m
    fleet_state_timeout_s: 10.0     # a fleet UAV silent this long loses its clusters to the others until it reports again; 0 = never

    # --- Battery (node only) ---
    battery_capacity_j: 0.0         # usable energy of a full battery (J), e.g. 324000 for 90 Wh; 0 = unlimited
    battery_reserve_fraction: 0.2   # share of battery_capacity_j kept back on landing (0 .. 0.99)
    battery_replan_fraction: 0.02   # replan when a UAV's energy moved by this share of the capacity since the last plan; 0 = every report

    # --- PX4 bridge (node only) ---
    px4_bridge: "off"               # off | monitor (UAV state and battery from PX4's /fmu/out) | offboard (and fly the plan in offboard mode)
    px4_namespace: ""               # PX4's PX4_UXRCE_DDS_NS; fleet: each UAV's PX4 in <px4_namespace>/<name>
    px4_acceptance_radius_m: 2.0    # within this distance of a hover point (3-D, m) the vehicle hovers there
