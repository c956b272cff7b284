name: deep
steps:
  - include: d1.yaml
#file d1.yaml
name: d1
steps:
  - include: d2.yaml
#file d2.yaml
name: d2
steps:
  - include: d3.yaml
#file d3.yaml
name: d3
steps:
  - include: d4.yaml
#file d4.yaml
name: d4
steps:
  - include: d5.yaml
#file d5.yaml
name: d5
steps:
  - include: d6.yaml
#file d6.yaml
name: d6
steps:
  - include: d7.yaml
#file d7.yaml
name: d7
steps:
  - include: d8.yaml
#file d8.yaml
name: d8
steps:
  - include: d9.yaml
#file d9.yaml
name: d9
steps:
  - include: d10.yaml
#file d10.yaml
name: d10
steps:
  - include: d11.yaml
#file d11.yaml
name: d11
steps:
  - include: d12.yaml
#file d12.yaml
name: d12
steps:
  - include: d13.yaml
#file d13.yaml
name: d13
steps:
  - include: d14.yaml
#file d14.yaml
name: d14
steps:
  - include: d15.yaml
#file d15.yaml
name: d15
steps:
  - include: d16.yaml
#file d16.yaml
name: d16
steps:
  - include: d17.yaml
#file d17.yaml
name: d17
steps:
  - include: d18.yaml
#file d18.yaml
name: d18
steps:
  - include: d19.yaml
#file d19.yaml
name: d19
steps:
  - include: d20.yaml
#file d20.yaml
name: d20
steps:
  - include: d21.yaml
#file d21.yaml
name: d21
steps:
  - include: d22.yaml
#file d22.yaml
name: d22
steps:
  - include: d23.yaml
#file d23.yaml
name: d23
steps:
  - include: d24.yaml
#file d24.yaml
name: d24
steps:
  - kind: soak
    name: s
    wait_stable: false
    duration_s: 1
