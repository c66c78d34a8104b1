alpha: 0.001
clearance: 0.03
drives:
  amax: 0.5
  jmax: 1.0
goal:
  pose:
  - 0.45
  - 0.7
grid:
  L: 128
mechanism:
  aspect: 1
  d: 1.0
  jmin: 0.05
  kind: two_rod
  lmax: 1.5
  lmin: 0.2
name: two_rod
safety: certified
start:
  pose:
  - -0.45
  - 0.75
vmax: 0.05
workpiece:
  extent:
  - -1.0
  - 1.0
  - -0.2
  - 1.5
  shapes:
  - disc:
    - 0.0
    - 0.7
    - 0.18
  size:
  - 200
  - 170
