uav_aoi_planner:
  ros__parameters:
    ils_kicks: 100000
