uav_aoi_planner:
  ros__parameters:
    rc_replans: 480
    rc_max_stall: 48
