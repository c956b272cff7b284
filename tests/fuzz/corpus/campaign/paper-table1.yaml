# Table 1 of the paper: the problem. Six cold and six warm starts, level at turntable 0 deg, no
# compensation. The paper's cold headings are ~0.27 deg off the warm ones: the north
# accelerometer ramps ~1e-4 g in the 5 min alignment after power-on, and eq. 14 turns that into
# 0.26 deg * sec(L) of heading. Each cold start needs its own 4 h soak: this runs about a day.
# Keys: docs/campaigns.md.
name: paper-table1
description: >-
  Table 1: 6 cold and 6 warm starts at turntable 0 deg, uncompensated.
steps:
  - kind: series
    name: table1-cold
    table: Table 1
    start: cold
    position: {outer_deg: 0}
    repeats: 6
    align: {duration_s: 300, coarse_s: 60}  # the paper's 5 min alignment
    compensation: [none]
    ambient_c: 20
    cold_soak_s: 14400  # unpowered until the IMU's inside has reached the air
  - kind: series
    name: table1-warm
    table: Table 1
    start: warm
    position: {outer_deg: 0}
    repeats: 6
    align: {duration_s: 300, coarse_s: 60}
    compensation: [none]
    ambient_c: 20
    preheat_s: 1800  # powered 30 min first: the power-on ramp is over
    # Off for 10 s before each trial: the IMU's software starts afresh, its sensors stay warm.
    restart_off_s: 10
