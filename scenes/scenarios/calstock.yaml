# Built-in scenario: calstock. Every key and its default: docs/scenarios.md.
# The origin is an approximate WGS84 position on the River Tamar near Calstock
# (ellipsoidal height: about 3 m above mean sea level plus the ~52 m EGM96 geoid separation);
# the waypoints follow the river only approximately — check against a chart before relying on them.
name: calstock
description: "Past Calstock quay and under the viaduct, heading north-west then west (~400 m)."
seed: 1
duration_s: 134          # route length 400 m at 6.0 kn, plus a few seconds
physics_step_s: 0.002
truth_rate_hz: 100
origin: {latitude_deg: 50.4968, longitude_deg: -4.2085, height_m: 56.0}
waves:
  spectrum: jonswap
  significant_height_m: 0.15   # estuary chop, sea state 1-2
  peak_period_s: 2.5
  direction_deg: 160.0        # towards, clockwise from north
  spreading_exponent: 6
  components: 48
  depth_m: 4.0
  steepness: 0.5
route:
  speed_kn: 6.0
  lookahead_m: 12
  waypoints_enu_m: [[0.0, 0.0], [-54.0, 54.0], [-126.0, 99.0], [-206.9, 126.0], [-287.9, 134.9], [-359.9, 134.9]]
imu:
  rate_hz: 250
  legacy_log: false
gps:
  rate_hz: 1
  horizontal_noise_m: 1.5
  latency_s: 0.12
outage:
  enabled: true
  start_s: 8.0      # GPS is lost after 8 s and stays lost: the outage covers most of the route
camera:
  rate_hz: 20
  exposure_s: 0.005
scene: {landmark: viaduct, landmark_s_m: 110}
estimator: {}
