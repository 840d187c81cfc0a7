uav_aoi_planner:
  ros__parameters:
    rc_max_stall: 20
