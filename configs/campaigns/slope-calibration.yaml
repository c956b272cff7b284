# Eq. 16 of the paper: the slope bias after a cold start, a cubic per axis (the paper found the
# three axes' ramps to follow the same trend) in the warm-up left, what the IMU's power history
# and its inner thermal time constants say of its inner state (docs/alignment.md, section 6). It
# is fitted to what is left after eq. 15, so the temperature calibration must exist first:
# `calibrations.temperature` runs it when nothing else provides its coefficients. The paper
# repeats cold starts at several temperatures; 0, 20 and 40 C span the ambients a bench sees,
# twice each so that one odd start does not bend the fit, and the restarts after 10 s to an hour
# off make the unit's time constants identifiable. Keys: docs/campaigns.md.
name: slope-calibration
description: >-
  Accelerometer slope bias after a cold start (eq. 16): 2 cold starts at each of 0, 20 and
  40 C, each recorded for 30 min from power-on, then restarts after 10 s, 5, 20 and 60 min off,
  each recorded for 10 min.
calibrations:
  temperature: temperature-calibration.yaml
steps:
  - kind: calibrate-slope
    name: slope-calibration
    position: {outer_deg: 0, middle_deg: 0, inner_deg: 0}  # level
    temperatures_c: [0, 20, 40]
    starts_per_temperature: 2
    # 4 h unpowered once the air is stable: the IMU's inside reaches the air, a true cold start.
    cold_soak_s: 14400
    # 30 min from power-on: the 5 min alignment window and the ramp's tail, so the fit is not
    # extrapolated over the window it corrects.
    record_s: 1800
    # After the cold starts at each temperature: off this long, then recorded from power-on.
    restart_off_s: [10, 300, 1200, 3600]
    restart_record_s: 600
