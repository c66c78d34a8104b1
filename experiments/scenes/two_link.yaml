# A two-drive scene defined directly in joint space (the paper's two-link illustrations).
name: two_link
mechanism: {kind: joint_space, m: 2, lmin: 0.0, lmax: 100.0}
forbidden:
  shapes: [{rect: [30.0, 45.0, 5.0, 50.0]}, {disc: [60.0, 70.0, 8.0]}]
grid: {L: 100}
start: {lengths: [10.0, 20.0]}
goal: {lengths: [70.0, 35.0]}
alpha: 0.001
vmax: 1.0
