# Three short warm starts, raw only: what the daemon tests run through benchd in seconds.
name: daemon-warm
steps:
  - kind: series
    name: warm
    start: warm
    positions: [{outer_deg: 0}, {outer_deg: 90}, {outer_deg: 180}]
    align: {duration_s: 60, coarse_s: 20}
    compensation: [none]
    preheat_s: 60
