# Built-in scenario: cotehele. Every key and its default: docs/scenarios.md.
# The origin is an approximate WGS84 position on the River Tamar near Cotehele
# (ellipsoidal height: about 3 m above mean sea level plus the ~52 m EGM96 geoid separation);
# the waypoints follow the river only approximately — check against a chart before relying on them.
name: cotehele
description: "Along Cotehele Quay and round the bend downstream, heading south then south-east (~450 m)."
seed: 1
duration_s: 142          # 5 s at the quay, then 450 m at 4-6.5 kn with the ebb: the route end at ~140 s
physics_step_s: 0.002
truth_rate_hz: 100
origin: {latitude_deg: 50.493, longitude_deg: -4.2225, height_m: 55.0}
waves:
  spectrum: jonswap
  significant_height_m: 0.15   # estuary chop, sea state 1-2
  peak_period_s: 2.5
  direction_deg: 250.0        # towards, clockwise from north
  spreading_exponent: 6
  components: 48
  depth_m: 4.0
  steepness: 0.5
# The world (docs/scenarios.md, "The world"): The ebb building, a southerly; slows round the bend by the quay.
# The stream follows the deep channel, which swings across the boat's line between the banks.
current:
  speed_mps: 0.7          # neap ebb peak
  tide_time_h: 11.5       # the ebb building: 0.62 m/s down the river, with the boat
  axis_enu_m: [[-14.6, 58.2], [0.0, 0.0], [33.0, -74.5], [47.9, -166.6], [128.2, -217.7], [192.5, -290.7], [292.3, -294.4], [372.2, -297.4]]
  width_m: 140
  variation: 0.25         # narrows and bends along the reach
  wavelength_m: 150
  turbulence_mps: 0.08    # eddies
  turbulence_tau_s: 20
wind:
  speed_mps: 6.0          # a moderate southerly, gusting
  direction_deg: 180
  gust_std_mps: 1.5
  gust_tau_s: 10.0
route:
  speed_kn: 6.0
  speeds_kn: [6.0, 6.5, 6.5, 4.0, 4.5, 6.0]    # slows round the bend by the quay
  start_hold_s: 5.0       # lies at the quay while the crew powers up (the gyro bias is measured)
  lookahead_m: 12
  waypoints_enu_m: [[0.0, 0.0], [19.9, -79.4], [59.6, -158.8], [119.1, -228.3], [198.5, -278.0], [287.9, -307.7]]
imu:
  rate_hz: 250
  legacy_log: false
gps:
  rate_hz: 1
  horizontal_noise_m: 1.5
  latency_s: 0.12
outage:
  enabled: true
  start_s: 20.0     # under way for ~10 s after the hold (speed and crab known from the last fixes), then lost for good
camera:
  rate_hz: 20
  exposure_s: 0.005
scene: {}
estimator: {}
