# Built-in scenario: bohetherick. Every key and its default: docs/scenarios.md.
# The origin is an approximate WGS84 position on the River Tamar near Bohetherick
# (ellipsoidal height: about 3 m above mean sea level plus the ~52 m EGM96 geoid separation);
# the waypoints follow the river only approximately — check against a chart before relying on them.
name: bohetherick
description: "The reach below Bohetherick, between Calstock and Cotehele, heading south-west (~285 m)."
seed: 1
duration_s: 140          # 5 s at the quay, then 285 m at 4.5-6.5 kn against the flood: the route end at ~138 s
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
# The world (docs/scenarios.md, "The world"): Flood against the boat, a north-westerly; throttles back in the reach.
# The stream follows the deep channel, which swings across the boat's line between the banks.
current:
  speed_mps: 0.8          # neap flood peak on the channel axis
  tide_time_h: 7.0        # near the peak of the flood: 0.74 m/s up the river, against the boat
  axis_enu_m: [[49.9, 33.3], [0.0, 0.0], [-52.4, -51.6], [-132.1, -55.5], [-195.1, -97.5], [-265.5, -69.6], [-339.9, -40.1]]
  width_m: 140
  variation: 0.25         # narrows and bends along the reach
  wavelength_m: 150
  turbulence_mps: 0.08    # eddies
  turbulence_tau_s: 20
wind:
  speed_mps: 5.0          # a gentle-to-moderate north-westerly, gusting
  direction_deg: 315
  gust_std_mps: 1.2
  gust_tau_s: 6.0
route:
  speed_kn: 6.0
  speeds_kn: [6.0, 6.0, 6.5, 4.5, 5.5]     # throttles back in the narrows, then picks up
  start_hold_s: 5.0       # lies at the quay while the crew powers up (the gyro bias is measured)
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
  start_s: 20.0     # under way for ~10 s after the hold (speed and crab known from the last fixes), then lost for good
camera:
  rate_hz: 20
  exposure_s: 0.005
scene: {}
estimator: {}
