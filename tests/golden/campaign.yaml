# The golden campaign (tests/README.md, scripts/golden): a short fixed-seed run on the simulated
# bench (configs/bench.sim.yaml, seed 1) whose report.md and report.csv are committed beside it.
# An align step and a cold and a warm series of two trials each, aligned raw, with eq. 15 and
# with eq. 15 + 16 from the coefficients committed here (every-step.yaml's calibrations).
name: golden
coefficients: coefficients.json
steps:
  - kind: soak
    name: power-on
    set_point_c: 20
    imu_power: true
    duration_s: 600
  - kind: align
    name: align-45
    position: {outer_deg: 45, middle_deg: 5, inner_deg: -10}
    align: {duration_s: 120, coarse_s: 30}
    compensation: [none, temperature]
  - kind: series
    name: cold
    table: golden
    start: cold
    positions: [{outer_deg: 30}, {outer_deg: 210}]
    align: {duration_s: 120, coarse_s: 30}
    compensation: [none, temperature, temperature+slope]
    cold_soak_s: 3600
  - kind: series
    name: warm
    table: golden
    start: warm
    positions: [{outer_deg: 30}, {outer_deg: 210}]
    align: {duration_s: 120, coarse_s: 30}
    compensation: [none, temperature, temperature+slope]
    preheat_s: 300
