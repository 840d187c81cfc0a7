# Where a flying UAV is and what it carries: the node plans the rest of its mission from here.
std_msgs/Header header
# Position in the planning frame (header.frame_id), m; z is not used (plans fly at height_m).
geometry_msgs/Point position
# Clusters already collected on this mission: the node does not plan them again.
uint32[] collected_cluster_ids
# Packets on board now.
uint32 packets_on_board
# Sum of the current ages of the packets on board (s).
float64 age_on_board_s
# Age of the oldest packet on board (s).
float64 oldest_age_on_board_s
# Energy the battery still holds (J), for the budget of the next plan (the node keeps its
# battery_reserve_fraction of battery_capacity_j back); NaN: unknown, the node uses the newest
# sensor_msgs/BatteryState on battery_state, else a full battery_capacity_j.
float64 energy_remaining_j
