# The overnight run: the whole paper in its order. The two calibrations come first, so the
# compensated columns of Tables 2 and 3 use coefficients fitted in this very campaign; then the
# three tables. The included files' own `calibrations` are not used (steps only): the
# calibrations here are steps of their own. Keys: docs/campaigns.md.
name: paper-all
description: >-
  The paper end to end: eq. 15 and eq. 16 calibrations, then Tables 1, 2 and 3.
steps:
  - include: temperature-calibration.yaml
  - include: slope-calibration.yaml
  - include: paper-table1.yaml
  - include: paper-table2.yaml
  - include: paper-table3.yaml
