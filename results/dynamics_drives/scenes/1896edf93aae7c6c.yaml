alpha: 0.001
clearance: 0.03
drives:
  amax: 0.1
  jmax: 1.0
goal:
  pose:
  - 0.35
  - 0.0
  - 50
grid:
  L: 128
mechanism:
  aspect: 1
  jmin: 0.5
  kind: planar_3rpr
  lmax: 1.3
  lmin: 0.3
  phi_range:
  - 0
  - 90
  r: 0.4
  theta: 1.0
name: default
safety: certified
start:
  pose:
  - -0.35
  - 0.0
  - 40
vmax: 0.05
workpiece:
  extent:
  - -0.65
  - 0.65
  - -0.65
  - 0.65
  shapes:
  - rect:
    - -0.1
    - 0.1
    - -0.3
    - 0.3
  size:
  - 256
  - 256
