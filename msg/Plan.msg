# A data-collection flight: take off at start, hover at each waypoint in order, return to start.
uint8 STATUS_OK=0
uint8 STATUS_NO_CLUSTERS=1
uint8 STATUS_INFEASIBLE=2
# The planner failed (an error or a fault inside a solver); reason says how.
uint8 STATUS_FAILED=3
std_msgs/Header header
# Increases by one with every plan the node publishes.
uint32 plan_seq
uint8 status
# Strategy that produced the plan (exact, ls, ga, sa, ...).
string strategy
geometry_msgs/Point start
# Hover stops in visiting order.
Waypoint[] waypoints
# Sum over all packets of their age on return to the start (s).
float64 total_aoi
# Age of the first packet collected (s).
float64 oldest_aoi
# From take-off to landing (s).
float64 mission_time
# Propulsion and communication energy of the whole flight (J).
float64 energy
builtin_interfaces/Duration planning_time
# Why there is no plan when status is not STATUS_OK (empty otherwise).
string reason
