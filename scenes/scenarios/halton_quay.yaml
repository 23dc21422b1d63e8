# Built-in scenario: halton_quay. Every key and its default: docs/scenarios.md.
# The origin is an approximate WGS84 position on the River Tamar near Halton Quay
# (ellipsoidal height: about 3 m above mean sea level plus the ~52 m EGM96 geoid separation);
# the waypoints follow the river only approximately — check against a chart before relying on them.
name: halton_quay
description: "Downstream past Halton Quay on the Cornish bank, a gentle bend to the south-east (the paper's first route, ~340 m). This is the default scenario."
seed: 1
duration_s: 108          # 5 s at the quay, then 340 m at 4-6.5 kn with the ebb: the route end at ~106 s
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
# The world (docs/scenarios.md, "The world"): Mid-ebb with the boat, a south-westerly breeze; slows for the moorings.
# The stream follows the deep channel, which swings across the boat's line between the banks.
current:
  speed_mps: 1.0          # spring ebb peak on the channel axis (1.9 kn)
  tide_time_h: 1.0        # an hour after the peak of the ebb: 0.85 m/s down the river, with the boat
  axis_enu_m: [[-50.5, 32.4], [0.0, 0.0], [76.2, -32.3], [145.0, -92.9], [234.4, -80.4], [318.9, -103.5], [396.1, -124.6]]
  width_m: 140
  variation: 0.25         # narrows and bends along the reach
  wavelength_m: 150
  turbulence_mps: 0.08    # eddies
  turbulence_tau_s: 20
wind:
  speed_mps: 6.0          # a moderate breeze (Beaufort 4) from the south-west, gusting
  direction_deg: 225
  gust_std_mps: 1.5
  gust_tau_s: 8.0
route:
  speed_kn: 6.0
  speeds_kn: [6.0, 6.5, 4.0, 4.0, 6.0]     # slows past the moorings below the quay, then speeds up again
  start_hold_s: 5.0       # lies at the quay while the crew powers up (the gyro bias is measured)
  lookahead_m: 12
  waypoints_enu_m: [[0.0, 0.0], [69.6, -44.7], [149.1, -79.5], [233.6, -94.4], [318.1, -89.5]]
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
