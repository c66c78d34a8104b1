# The default scene. These parameters are ours, not the paper's:
# the paper gives no numeric mechanism parameters.
name: default
mechanism: {kind: planar_3rpr, theta: 1.0, r: 0.4, lmin: 0.30, lmax: 1.30, jmin: 0.5, aspect: 1, phi_range: [0, 90]}
workpiece:
  extent: [-0.65, 0.65, -0.65, 0.65]   # xmin, xmax, ymin, ymax
  size: [256, 256]                     # pixels along x and y (M+1, N+1)
  shapes: [{rect: [-0.1, 0.1, -0.3, 0.3]}]
clearance: 0.03
grid: {L: 128}
start: {pose: [-0.35, 0.0, 40]}          # x, y, phi (degrees)
goal: {pose: [0.35, 0.0, 50]}
alpha: 0.001
vmax: 0.05
