name: web
calibrations:
  temperature: w1.yaml
  slope: w1.yaml
steps:
  - kind: soak
    name: s
    wait_stable: false
    duration_s: 1
#file w1.yaml
name: w1
calibrations:
  temperature: w2.yaml
  slope: w2.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w2.yaml
name: w2
calibrations:
  temperature: w3.yaml
  slope: w3.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w3.yaml
name: w3
calibrations:
  temperature: w4.yaml
  slope: w4.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w4.yaml
name: w4
calibrations:
  temperature: w5.yaml
  slope: w5.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w5.yaml
name: w5
calibrations:
  temperature: w6.yaml
  slope: w6.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w6.yaml
name: w6
calibrations:
  temperature: w7.yaml
  slope: w7.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w7.yaml
name: w7
calibrations:
  temperature: w8.yaml
  slope: w8.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w8.yaml
name: w8
calibrations:
  temperature: w9.yaml
  slope: w9.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w9.yaml
name: w9
calibrations:
  temperature: w10.yaml
  slope: w10.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w10.yaml
name: w10
calibrations:
  temperature: w11.yaml
  slope: w11.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w11.yaml
name: w11
calibrations:
  temperature: w12.yaml
  slope: w12.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w12.yaml
name: w12
calibrations:
  temperature: w13.yaml
  slope: w13.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w13.yaml
name: w13
calibrations:
  temperature: w14.yaml
  slope: w14.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w14.yaml
name: w14
calibrations:
  temperature: w15.yaml
  slope: w15.yaml
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
#file w15.yaml
name: w15
steps:
  - kind: calibrate-temperature
    name: t
  - kind: calibrate-slope
    name: l
