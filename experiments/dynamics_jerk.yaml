# tripod run experiments/dynamics_jerk.yaml  ->  results/dynamics_jerk/
# Jerk-limited drives (drives.jmax, docs/dynamics.md; double-S profiles): the refiners that
# handle a jerk limit, `fir` (moving averages of the drive velocities, docs/dynamics.md
# section 4b) and `casadi_time` after it (a minimum-time OCP with one constant jerk per
# interval, docs/duration_refiners.md; pip install -e '.[casadi]'), beside the paths as they
# are (rest at every corner). The default and narrow scenes at L = 64 on the grid-mode B (to
# keep the run near 10 minutes), vmax 0.05, amax in {0.1, 0.5} x jmax in {1.0, 5.0}. Seeders:
# one `wave` descent (seed 0) and `clear`'s three wall-avoiding paths (weights 0, 0.05, 0.25;
# `clear` does not use the seed), so one seed. Rows carry duration_bound (the Theorem 2
# bound under vmax and amax, docs/dynamics.md) and gap_dynamic.
name: dynamics_jerk
output: ../results/dynamics_jerk
seeds: [0]
# jmax is set per scene entry (a swept jmax is checked before the swept amax is applied, and a
# jerk limit needs an acceleration limit), amax is swept (the dynamics report groups by it).
scenes:
  - {file: scenes/default.yaml, name: default_L64_j1, set: {grid.L: 64, safety: grid, drives.amax: 0.1, drives.jmax: 1.0}}
  - {file: scenes/default.yaml, name: default_L64_j5, set: {grid.L: 64, safety: grid, drives.amax: 0.1, drives.jmax: 5.0}}
  - {file: scenes/narrow.yaml, name: narrow_L64_j1, set: {grid.L: 64, safety: grid, drives.amax: 0.1, drives.jmax: 1.0}}
  - {file: scenes/narrow.yaml, name: narrow_L64_j5, set: {grid.L: 64, safety: grid, drives.amax: 0.1, drives.jmax: 5.0}}
sweep:
  drives.amax: [0.1, 0.5]
seeders:
  - {name: wave, n: 1}
  - {name: clear, n: 3}
refiners:
  - []
  - [fir]
  - [fir, casadi_time]
executor: {kind: processes, workers: 2}
time_limit: 600
