# A pocketing job on the default scene's workpiece: 7 parallel passes across the part's upper half
# (15 s each, reversible: the zig-zag is the router's choice), in the file's order (fixed), from and
# back to home. Drives: vmax 0.05, amax 0.1.
# tripod program experiments/programs/pocket.yaml --out results/programs/pocket
name: pocket
mechanism: {kind: planar_3rpr, theta: 1.0, r: 0.4, lmin: 0.30, lmax: 1.30, jmin: 0.5, aspect: 1, phi_range: [0, 90]}
workpiece:
  extent: [-0.65, 0.65, -0.65, 0.65]   # xmin, xmax, ymin, ymax
  size: [256, 256]                     # pixels along x and y (M+1, N+1)
  shapes: [{rect: [-0.1, 0.1, -0.3, 0.3]}]
clearance: 0.03
grid: {L: 128}
drives: {vmax: 0.05, amax: 0.1}
program:
  order: fixed
  home: {pose: [-0.45, 0.0, 45]}
  stages:
    - {start: {pose: [-0.17, 0.0, 45]}, end: {pose: [0.17, 0.0, 45]}, duration: 15.0, reversible: true}
    - {start: {pose: [-0.17, 0.04, 45]}, end: {pose: [0.17, 0.04, 45]}, duration: 15.0, reversible: true}
    - {start: {pose: [-0.17, 0.08, 45]}, end: {pose: [0.17, 0.08, 45]}, duration: 15.0, reversible: true}
    - {start: {pose: [-0.17, 0.12, 45]}, end: {pose: [0.17, 0.12, 45]}, duration: 15.0, reversible: true}
    - {start: {pose: [-0.17, 0.16, 45]}, end: {pose: [0.17, 0.16, 45]}, duration: 15.0, reversible: true}
    - {start: {pose: [-0.17, 0.2, 45]}, end: {pose: [0.17, 0.2, 45]}, duration: 15.0, reversible: true}
    - {start: {pose: [-0.17, 0.24, 45]}, end: {pose: [0.17, 0.24, 45]}, duration: 15.0, reversible: true}
