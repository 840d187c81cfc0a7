uav_aoi_planner:
  ros__parameters:
    rc_kicks: 4
