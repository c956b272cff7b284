# Two short series, cold and warm: the resume and time-scale tests run it (about 3 h of bench
# time, a second or two of real time).
name: series
steps:
  - kind: series
    name: cold
    start: cold
    position: {outer_deg: 90}
    repeats: 2
    align: {duration_s: 120, coarse_s: 30}
    cold_soak_s: 3600
  - kind: series
    name: warm
    start: warm
    position: {outer_deg: 90}
    repeats: 2
    align: {duration_s: 120, coarse_s: 30}
    preheat_s: 300
