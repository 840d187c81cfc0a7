uav_aoi_planner:
  ros__parameters:
    ls_time_limit_s: 30.0
    ls_max_stall: 100000
