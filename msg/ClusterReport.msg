# One cluster head's report: where the head is and how many sensor nodes it serves.
# The planner keeps one entry per cluster_id: UPSERT adds or replaces it, REMOVE drops it.
uint8 ACTION_UPSERT=0
uint8 ACTION_REMOVE=1
# Time of the report; frame_id is the planar map frame the position is given in.
std_msgs/Header header
uint32 cluster_id
# Ground position of the cluster head in metres (z is ignored).
geometry_msgs/Point position
# Ordinary nodes whose packets the head collects.
uint32 node_count
uint8 action
