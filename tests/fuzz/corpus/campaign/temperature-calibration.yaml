# Eq. 15 of the paper: each accelerometer's bias as a cubic in the IMU's own temperature reading,
# A = k0 + k1 T + k2 T^2 + k3 T^3, fitted per axis. The paper takes the chamber from ambient to
# 60 C, down to -40 C and back up to 60 C with the IMU powered and level, and records the whole
# way: 3.7, 8.5 and 6.5 mg of bias change over that range on x, y and z before compensation,
# about 0.5 mg after (its Figs. 1-6). Keys: docs/campaigns.md.
name: temperature-calibration
description: >-
  Accelerometer bias against IMU temperature (eq. 15): chamber 20 -> 60 -> -40 -> 60 C,
  IMU powered and level, recorded through every ramp and dwell.
steps:
  - kind: calibrate-temperature
    name: temperature-calibration
    position: {outer_deg: 0, middle_deg: 0, inner_deg: 0}  # level: gravity on z only
    ambient_c: 20
    # An hour powered first, so that the warm-up ramp after power-on (eq. 16's effect, which
    # settles within tens of minutes) is over and does not leak into the temperature fit.
    preheat_s: 3600
    profile_c: [60, -40, 60]
    # Half an hour at each set point once the air is stable, so that the sensors inside the
    # IMU case catch up with the air and the cubic sees the ends of its range.
    dwell_s: 1800
