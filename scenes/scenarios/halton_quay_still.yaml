# Built-in scenario: halton_quay_still (still water, calm, one speed, MEMS IMU, no hold). Every key and its default: docs/scenarios.md.
# The origin is an approximate WGS84 position on the River Tamar near Halton Quay
# (ellipsoidal height: about 3 m above mean sea level plus the ~52 m EGM96 geoid separation);
# the waypoints follow the river only approximately — check against a chart before relying on them.
name: halton_quay_still
description: "Still water, no wind, one speed, the MEMS IMU: the world before tide and weather (the former halton_quay, kept so its numbers stay reproducible). Downstream past Halton Quay on the Cornish bank, a gentle bend to the south-east (the paper's first route, ~340 m). This is the default scenario."
seed: 1
duration_s: 115          # route length 340 m at 6.0 kn, plus a few seconds
physics_step_s: 0.002
truth_rate_hz: 100
origin: {latitude_deg: 50.487, longitude_deg: -4.233, height_m: 55.0}
waves:
  spectrum: jonswap
  significant_height_m: 0.15   # estuary chop, sea state 1-2
  peak_period_s: 2.5
  direction_deg: 200.0        # towards, clockwise from north
  spreading_exponent: 6
  components: 48
  depth_m: 4.0
  steepness: 0.5
route:
  speed_kn: 6.0
  lookahead_m: 12
  waypoints_enu_m: [[0.0, 0.0], [69.6, -44.7], [149.1, -79.5], [233.6, -94.4], [318.1, -89.5]]
imu:
  grade: mems      # the former default (EuRoC's ADIS16448)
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
scene: {}
estimator: {}
