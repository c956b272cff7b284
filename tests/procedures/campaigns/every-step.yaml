# Every step kind once, with short soaks, preheats and records: what the campaign-run tests use
# to exercise the runner against the simulators in seconds.
name: every-step
steps:
  - kind: soak
    name: soak-25
    set_point_c: 25
    imu_power: true
    duration_s: 600
  - kind: align
    name: align-45
    position: {outer_deg: 45, middle_deg: 5, inner_deg: -10}
    align: {duration_s: 120, coarse_s: 30}
  - kind: calibrate-temperature
    name: temperature
    ambient_c: 20
    preheat_s: 600
    profile_c: [30, 10]
    dwell_s: 600
  - kind: calibrate-slope
    name: slope
    temperatures_c: [20]
    starts_per_temperature: 2
    cold_soak_s: 14400  # the case reaches the air (30 min lag) to 0.03 %
    record_s: 600
    restart_off_s: [10, 600]  # two off times besides the soak: the unpowered time constant
    restart_record_s: 300
  - kind: series
    name: cold
    start: cold
    positions: [{outer_deg: 30}, {outer_deg: 210}]
    align: {duration_s: 120, coarse_s: 30}
    compensation: [none, temperature, temperature+slope]
    cold_soak_s: 14400  # the case reaches the air (30 min lag) to 0.03 %
  - kind: series
    name: warm
    start: warm
    position: {outer_deg: 300, middle_deg: -3}
    repeats: 2
    align: {duration_s: 120, coarse_s: 30}
    compensation: [none, temperature, temperature+slope]
    preheat_s: 300
  - kind: series
    name: restart
    start: restart
    position: {outer_deg: 120}
    align: {duration_s: 120, coarse_s: 30}
    compensation: [none, temperature, temperature+slope]
    preheat_s: 600
    off_s: 10
  # The characterisation steps last: their triads would otherwise be applied under the
  # calibrations above (docs/characterisation.md).
  - kind: calibrate-static-multiposition
    name: tumble
    positions: 6
    preheat_s: 0
    dwell_s: 60
  - kind: calibrate-rate
    name: rate-runs
    rate_dps: 20
    revolutions: 1
    preheat_s: 0
  - kind: static-record
    name: record
    start: warm
    preheat_s: 0
    duration_s: 600
    cluster_times_s: [1, 10]
    averaging_s: 60
