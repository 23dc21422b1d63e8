# Built-in scenario: bohetherick. Every key and its default: docs/scenarios.md.
# The origin is an approximate WGS84 position on the River Tamar near Bohetherick
# (ellipsoidal height: about 3 m above mean sea level plus the ~52 m EGM96 geoid separation);
# the waypoints follow the river only approximately — check against a chart before relying on them.
name: bohetherick
description: "The reach below Bohetherick, between Calstock and Cotehele, heading south-west (~285 m)."
seed: 1
duration_s: 97          # route length 285 m at 6.0 kn, plus a few seconds
physics_step_s: 0.002
truth_rate_hz: 100
origin: {latitude_deg: 50.499, longitude_deg: -4.225, height_m: 55.0}
waves:
  spectrum: jonswap
  significant_height_m: 0.15   # estuary chop, sea state 1-2
  peak_period_s: 2.5
  direction_deg: 30.0        # towards, clockwise from north
  spreading_exponent: 6
  components: 48
  depth_m: 4.0
  steepness: 0.5
route:
  speed_kn: 6.0
  lookahead_m: 12
  waypoints_enu_m: [[0.0, 0.0], [-59.0, -39.3], [-127.8, -68.8], [-196.6, -83.6], [-265.5, -83.6]]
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
scene: {landmark: wooded_bends, landmark_s_m: 100}
estimator: {}
