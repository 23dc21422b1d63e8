# Built-in scenario: calstock. Every key and its default: docs/scenarios.md.
# The origin is an approximate WGS84 position on the River Tamar near Calstock
# (ellipsoidal height: about 3 m above mean sea level plus the ~52 m EGM96 geoid separation);
# the waypoints follow the river only approximately — check against a chart before relying on them.
name: calstock
description: "Past Calstock quay and under the viaduct, heading north-west then west (~400 m)."
seed: 1
duration_s: 136          # 5 s at the quay, then 400 m at 4-6.5 kn with the late ebb: the route end at ~134 s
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
# The world (docs/scenarios.md, "The world"): Late ebb, a westerly on the nose; slow under the viaduct.
# The stream follows the deep channel, which swings across the boat's line between the banks.
current:
  speed_mps: 1.4          # spring ebb peak, fast under the viaduct
  tide_time_h: 2.2        # late ebb: 0.62 m/s down the river, with the boat
  axis_enu_m: [[42.4, -42.4], [0.0, 0.0], [-62.6, 43.0], [-120.0, 111.7], [-209.9, 112.3], [-287.1, 148.9], [-359.9, 120.9], [-434.6, 92.2]]
  width_m: 140
  variation: 0.25         # narrows and bends along the reach
  wavelength_m: 150
  turbulence_mps: 0.08    # eddies
  turbulence_tau_s: 20
wind:
  speed_mps: 7.0          # a fresh westerly on the nose, gusting
  direction_deg: 270
  gust_std_mps: 2.0
  gust_tau_s: 8.0
route:
  speed_kn: 6.0
  speeds_kn: [6.0, 6.0, 4.0, 4.0, 6.5, 6.5]    # slow under the viaduct and past the quay
  start_hold_s: 5.0       # lies at the quay while the crew powers up (the gyro bias is measured)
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
  start_s: 20.0     # under way for ~10 s after the hold (speed and crab known from the last fixes), then lost for good
camera:
  rate_hz: 20
  exposure_s: 0.005
scene: {}
estimator: {}
