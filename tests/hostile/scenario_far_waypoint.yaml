# Hostile: a waypoint 1e15 m away. The estuary generator used to segfault on it (and to run for
# ever at 1e5-1e9 m); the scenario's route bounds reject it by key.
name: far_waypoint
duration_s: 2
route:
  waypoints_enu_m: [[0, 0], [1e15, 0]]
