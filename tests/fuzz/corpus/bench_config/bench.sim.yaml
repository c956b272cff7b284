# The bench against its simulators (bench devsim, and in-process runs). Every key is described
# in docs/bench-config.md. Port 0: the simulator picks a free port and `bench devsim` prints it.
site:
  latitude_deg: 29.5   # the paper's site
  height_m: 300

devices:
  turntable:
    profile: turntable-3axis         # configs/devices/turntable-3axis.yaml
    endpoint: tcp://127.0.0.1:0?unit=1
    response_timeout_ms: 200
    retries: 2
    poll_interval_ms: 50
  chamber:
    profile: chamber-watlow-f4
    endpoint: tcp://127.0.0.1:0?unit=1
    response_timeout_ms: 500         # an F4 behind a serial gateway answers in tens of ms
    retries: 2
    poll_interval_ms: 1000
  power:
    profile: power-relay
    endpoint: tcp://127.0.0.1:0?unit=1
    imu_output: output_1
    imu_feedback: feedback_1
    safe_state: keep                 # a fault must not spoil a warm start

limits:
  turntable:
    watchdog_s: 2
    outer:
      continuous: true
      max_rate_dps: 20
      max_accel_dps2: 10
      in_position_tolerance_deg: 0.001
      settle_time_s: 1
    middle:
      min_deg: -90
      max_deg: 90
      max_rate_dps: 10
      max_accel_dps2: 10
      in_position_tolerance_deg: 0.001
      settle_time_s: 1
    inner:
      min_deg: -180
      max_deg: 180
      max_rate_dps: 10
      max_accel_dps2: 10
      in_position_tolerance_deg: 0.001
      settle_time_s: 1
  chamber:
    min_set_point_c: -45
    max_set_point_c: 65
    max_ramp_c_per_min: 2
    safe_set_point_c: 20
    stable_band_c: 0.2
    stable_time_s: 300

imu:
  serial: SIM-0001     # coefficients are stored per IMU serial number
  rate_hz: 200
  base_id: 0x100
  fd: true             # one CAN FD frame per sample (docs/can-protocol.md)
  max_loss_fraction: 0 # a trial that lost any sample is repeated
  heading_accuracy_deg: 0.05 # the IMU's specified heading accuracy (1 sigma), for the report

simulation:            # simulators in-process: `bench run` needs no hardware
  seed: 1
