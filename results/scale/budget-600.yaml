uav_aoi_planner:
  ros__parameters:
    rc_replans: 600
    rc_max_stall: 60
