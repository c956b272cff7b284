# Table 2 of the paper: the cure at a fixed point. Six cold and six warm starts at turntable
# 90 deg, each aligned three times from the same recording: raw, with eq. 15, and with eq. 15
# and eq. 16. With both the paper gets 1-sigma 0.046 deg cold against 0.043 deg warm. At 90 deg
# the north-equivalent accelerometer is another axis than at 0 deg (Table 1), so the slope
# model is tried on an axis Table 1 did not show. Keys: docs/campaigns.md.
name: paper-table2
description: >-
  Table 2: 6 cold and 6 warm starts at turntable 90 deg, raw and compensated.
# Run first when neither the store, an earlier step nor a coefficients file has them.
calibrations:
  temperature: temperature-calibration.yaml
  slope: slope-calibration.yaml
steps:
  - kind: series
    name: table2-cold
    table: Table 2
    start: cold
    position: {outer_deg: 90}
    repeats: 6
    align: {duration_s: 300, coarse_s: 60}
    compensation: [none, temperature, temperature+slope]
    ambient_c: 20
    cold_soak_s: 14400
  - kind: series
    name: table2-warm
    table: Table 2
    start: warm
    position: {outer_deg: 90}
    repeats: 6
    align: {duration_s: 300, coarse_s: 60}
    compensation: [none, temperature, temperature+slope]
    ambient_c: 20
    preheat_s: 1800
    restart_off_s: 10
