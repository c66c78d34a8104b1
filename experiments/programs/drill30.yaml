# A drilling job around the default scene's workpiece: 26 holes (dwells of 2 s at their approach
# poses, 0.05-0.12 outside the part, random tool angles) and 4 reversible passes along its sides
# (12 s each); free order, home beside the part. Drives: vmax 0.05, amax 0.1.
# tripod program experiments/programs/drill30.yaml --out results/programs/drill30
name: drill30
mechanism: {kind: planar_3rpr, theta: 1.0, r: 0.4, lmin: 0.30, lmax: 1.30, jmin: 0.5, aspect: 1, phi_range: [0, 90]}
workpiece:
  extent: [-0.65, 0.65, -0.65, 0.65]   # xmin, xmax, ymin, ymax
  size: [256, 256]                     # pixels along x and y (M+1, N+1)
  shapes: [{rect: [-0.1, 0.1, -0.3, 0.3]}]
clearance: 0.03
grid: {L: 128}
drives: {vmax: 0.05, amax: 0.1}
program:
  order: free
  home: {pose: [-0.45, 0.0, 45]}
  stages:
    - {start: {pose: [-0.1673, 0.1858, 30.9]}, end: {pose: [-0.1673, 0.1858, 30.9]}, duration: 2.0}
    - {start: {pose: [0.2081, 0.0, 52.9]}, end: {pose: [0.2081, 0.0, 52.9]}, duration: 2.0}
    - {start: {pose: [-0.07, 0.36, 40]}, end: {pose: [0.07, 0.36, 40]}, duration: 12.0, reversible: true}
    - {start: {pose: [0.193, 0.0627, 61.0]}, end: {pose: [0.193, 0.0627, 61.0]}, duration: 2.0}
    - {start: {pose: [-0.1535, -0.1705, 57.9]}, end: {pose: [-0.1535, -0.1705, 57.9]}, duration: 2.0}
    - {start: {pose: [-0.0811, 0.3818, 27.3]}, end: {pose: [-0.0811, 0.3818, 27.3]}, duration: 2.0}
    - {start: {pose: [-0.1581, -0.2176, 34.6]}, end: {pose: [-0.1581, -0.2176, 34.6]}, duration: 2.0}
    - {start: {pose: [-0.0868, -0.4086, 33.8]}, end: {pose: [-0.0868, -0.4086, 33.8]}, duration: 2.0}
    - {start: {pose: [-0.16, -0.2, 45]}, end: {pose: [-0.16, 0.2, 45]}, duration: 12.0, reversible: true}
    - {start: {pose: [0.1363, -0.3062, 40.0]}, end: {pose: [0.1363, -0.3062, 40.0]}, duration: 2.0}
    - {start: {pose: [-0.1805, 0.1042, 29.8]}, end: {pose: [-0.1805, 0.1042, 29.8]}, duration: 2.0}
    - {start: {pose: [-0.07, -0.36, 50]}, end: {pose: [0.07, -0.36, 50]}, duration: 12.0, reversible: true}
    - {start: {pose: [0.1168, -0.3596, 57.3]}, end: {pose: [0.1168, -0.3596, 57.3]}, duration: 2.0}
    - {start: {pose: [-0.2027, 0.0, 48.3]}, end: {pose: [-0.2027, 0.0, 48.3]}, duration: 2.0}
    - {start: {pose: [0.043, -0.409, 28.4]}, end: {pose: [0.043, -0.409, 28.4]}, duration: 2.0}
    - {start: {pose: [0.1376, 0.3091, 68.5]}, end: {pose: [0.1376, 0.3091, 68.5]}, duration: 2.0}
    - {start: {pose: [0.1999, -0.065, 59.5]}, end: {pose: [0.1999, -0.065, 59.5]}, duration: 2.0}
    - {start: {pose: [-0.1535, -0.0161, 38.5]}, end: {pose: [-0.1535, -0.0161, 38.5]}, duration: 2.0}
    - {start: {pose: [-0.1484, -0.0857, 29.7]}, end: {pose: [-0.1484, -0.0857, 29.7]}, duration: 2.0}
    - {start: {pose: [0.1325, -0.2295, 62.9]}, end: {pose: [0.1325, -0.2295, 62.9]}, duration: 2.0}
    - {start: {pose: [-0.1157, 0.356, 34.8]}, end: {pose: [-0.1157, 0.356, 34.8]}, duration: 2.0}
    - {start: {pose: [-0.215, 0.0457, 55.4]}, end: {pose: [-0.215, 0.0457, 55.4]}, duration: 2.0}
    - {start: {pose: [0.1175, 0.3618, 47.2]}, end: {pose: [0.1175, 0.3618, 47.2]}, duration: 2.0}
    - {start: {pose: [-0.1257, -0.3868, 53.5]}, end: {pose: [-0.1257, -0.3868, 53.5]}, duration: 2.0}
    - {start: {pose: [0.0839, 0.3947, 46.2]}, end: {pose: [0.0839, 0.3947, 46.2]}, duration: 2.0}
    - {start: {pose: [-0.0408, -0.3883, 29.9]}, end: {pose: [-0.0408, -0.3883, 29.9]}, duration: 2.0}
    - {start: {pose: [0.16, -0.2, 45]}, end: {pose: [0.16, 0.2, 45]}, duration: 12.0, reversible: true}
    - {start: {pose: [-0.1418, 0.2457, 46.8]}, end: {pose: [-0.1418, 0.2457, 46.8]}, duration: 2.0}
    - {start: {pose: [0.0, 0.3514, 46.4]}, end: {pose: [0.0, 0.3514, 46.4]}, duration: 2.0}
    - {start: {pose: [-0.0, -0.3772, 39.0]}, end: {pose: [-0.0, -0.3772, 39.0]}, duration: 2.0}
