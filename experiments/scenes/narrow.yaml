# A narrow passage (ours, not the paper's): the default 3-RPR mechanism, endpoints and
# clearance, with the workpiece a wall across the whole workspace (|x| <= 0.08) that leaves
# one slot, y in [-0.445, -0.355], far from the straight joint-space line (which crosses the
# wall near y = 0). The platform centre must keep R = 0.03 from the wall, so it passes through
# a channel 0.03 wide in y and 0.22 long in x.
# Checked (`tripod grid` + a 26-connected erosion test): start and goal are connected; one
# erosion by the 3x3x3 cube disconnects the two sides at L = 64 (the passage is at most 2
# cells thick), two erosions at L = 128 (at most 4 cells). Bound: 0.9219 at both L (the
# straight line would give 0.750; the default scene's bound is 0.859).
name: narrow
mechanism: {kind: planar_3rpr, theta: 1.0, r: 0.4, lmin: 0.30, lmax: 1.30, jmin: 0.5, aspect: 1, phi_range: [0, 90]}
workpiece:
  extent: [-0.65, 0.65, -0.65, 0.65]   # xmin, xmax, ymin, ymax
  size: [256, 256]                     # pixels along x and y (M+1, N+1)
  shapes:
    - {rect: [-0.08, 0.08, -0.65, -0.445]}   # the wall below the slot
    - {rect: [-0.08, 0.08, -0.355, 0.65]}    # and above it
clearance: 0.03
grid: {L: 128}
start: {pose: [-0.35, 0.0, 40]}          # x, y, phi (degrees)
goal: {pose: [0.35, 0.0, 50]}
alpha: 0.001
vmax: 0.05
