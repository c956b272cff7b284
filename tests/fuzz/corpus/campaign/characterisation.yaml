# The IMU's own characterisation on the same bench (docs/characterisation.md): the accelerometer
# triad from an 18-position static tumble, the gyro triad from rate runs of the outer axis, a
# 4 h static record for the Allan deviation and the in-run bias stability, a cold start recorded
# for 1 h for the warm-up time, and six warm starts for the turn-on-to-turn-on repeatability.
# The triads are stored as coefficient sets (accelerometer-triad, gyro-triad) and applied
# before eq. 15/16 by the campaigns that follow. Keys: docs/campaigns.md.
name: imu-calibration
description: >-
  Multi-position and rate calibration of both triads, Allan deviation of a 4 h static record,
  warm-up time, turn-on repeatability.
steps:
  - kind: calibrate-static-multiposition
    name: tumble
    positions: 18     # each axis up and down, and the twelve diagonals between them
    ambient_c: 20
    preheat_s: 3600   # warm: no warm-up left to read as bias
    dwell_s: 300      # 10 micro-g/sqrt(Hz) averages to 0.6 micro-g over 5 min
  - kind: calibrate-rate
    name: rate-runs
    rate_dps: 10      # +-10 deg/s with z, y and x up
    revolutions: 4    # whole turns: the horizontal Earth rate averages out
    ambient_c: 20
    preheat_s: 0      # still warm from the tumble
  - kind: static-record
    name: allan-4h
    start: warm
    position: {outer_deg: 0}
    ambient_c: 20
    preheat_s: 0
    duration_s: 14400            # 4 h: the bias instability's flat part near 1000 s
    cluster_times_s: [1, 100, 1000]
    averaging_s: 100
  - kind: static-record
    name: warm-up
    start: cold
    position: {outer_deg: 0}
    ambient_c: 20
    cold_soak_s: 14400
    duration_s: 3600
    warmup_band_ug: 20           # settled when the bias stays within 20 micro-g of its level
  - kind: series
    name: turn-on
    table: Turn-on repeatability
    start: warm
    position: {outer_deg: 0}
    repeats: 6
    compensation: [none]
    ambient_c: 20
    preheat_s: 1800
    restart_off_s: 10
