# A real two-drive mechanism: a point held by two rods from pivots at (-d/2, 0) and (d/2, 0),
# with a disc-shaped workpiece between start and goal. Parameters are ours.
name: two_rod
mechanism: {kind: two_rod, d: 1.0, lmin: 0.2, lmax: 1.5, jmin: 0.05, aspect: 1}
workpiece:
  extent: [-1.0, 1.0, -0.2, 1.5]
  size: [200, 170]
  shapes: [{disc: [0.0, 0.7, 0.18]}]
clearance: 0.03
grid: {L: 128}
start: {pose: [-0.45, 0.75]}
goal: {pose: [0.45, 0.7]}
alpha: 0.001
vmax: 0.05
