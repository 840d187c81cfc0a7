# One UAV's share of a fleet plan; its own plan, with the same plan_seq, is on /<uav>/plan.
string uav
# The clusters it visits, in visiting order.
uint32[] cluster_ids
# Its total AoI and mission time (s), as in its Plan.
float64 total_aoi
float64 mission_time
# The uav_state it was planned from (0: none, from its base before take-off), as in its Plan.
uint32 uav_state_seq
# Its energy budget and the margin its plan leaves (J), as in its Plan (NaN: unlimited).
float64 energy_budget_j
float64 energy_margin_j
