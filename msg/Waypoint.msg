# One hover stop of a plan.
uint32 cluster_id
# Hover point in the map frame, at the flight height (m).
geometry_msgs/Point position
# How long to hover here while the cluster's data is uploaded.
builtin_interfaces/Duration hover_duration
# Arrival at this point, counted from take-off at the plan's start.
builtin_interfaces/Duration time_from_start
uint32 node_count
