# Table 3 of the paper: the cure over a full circle. One cold and one warm start at each of
# turntable 0, 60, ..., 300 deg, aligned raw, with eq. 15, and with eq. 15 and eq. 16. Turning
# the heading makes each horizontal accelerometer the north one in turn (eq. 14), so every
# axis' model is put to the test; the paper gets 1-sigma 0.033 deg cold against 0.025 deg warm.
# Keys: docs/campaigns.md.
name: paper-table3
description: >-
  Table 3: a cold and a warm start at each of turntable 0, 60, ..., 300 deg, raw and
  compensated.
calibrations:
  temperature: temperature-calibration.yaml
  slope: slope-calibration.yaml
steps:
  - kind: series
    name: table3-cold
    table: Table 3
    start: cold
    full_circle: {step_deg: 60}
    repeats: 1
    align: {duration_s: 300, coarse_s: 60}
    compensation: [none, temperature, temperature+slope]
    ambient_c: 20
    cold_soak_s: 14400
  - kind: series
    name: table3-warm
    table: Table 3
    start: warm
    full_circle: {step_deg: 60}
    repeats: 1
    align: {duration_s: 300, coarse_s: 60}
    compensation: [none, temperature, temperature+slope]
    ambient_c: 20
    preheat_s: 1800
    restart_off_s: 10
