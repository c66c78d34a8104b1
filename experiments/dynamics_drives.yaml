# tripod run experiments/dynamics_drives.yaml  ->  results/dynamics_drives/
# The dynamics sweep with exact ends (rows run from the requested start to goal lengths and
# carry the bound of those ends, duration_bound; docs/dynamics.md) and jerk-limited drives.
# The groups of experiments/dynamics_fir.yaml: the default, narrow and two-rod scenes at
# L = 64 and 128 on certified B, vmax 0.05 (the scenes'), amax in {0.1, 0.5, 2.0}; and the jmax
# groups: jmax in {1.0, 5.0} at amax 0.1 and 0.5 (double-S drives, the Theorem 2 bound). The
# limits are one swept list of `drives` mappings, so each mapping is a group and its keys are
# the row columns drives.amax and drives.jmax (empty without a jerk limit).
# Seeders: `clear` (its three wall-avoiding paths, weights 0, 0.05, 0.25, made for fir;
# docs/duration_refiners.md), one `wave` descent and `turn_wavefront` (the fastest grid path
# when the drives rest at corners, what `blend` is made for). Refiners: the paths as they are,
# `fir`, `fir` then `casadi_time` (the minimum-time OCP warm-started from fir's motion; pip
# install -e '.[casadi]'), and `blend`. `blend` does not take a jerk limit (its rows there are
# refiner_gave_up, in no time). One seed: `clear` and `turn_wavefront` do not use it.
# Run time on 2 cores, estimated from two subsets of 12 of its 126 jobs (default L64 and
# narrow L128 at amax 0.1 and amax 0.5 jmax 1.0: 98 s serial; default and two-rod L128 at
# amax 2.0 and amax 0.1 jmax 5.0: 104 s with 2 workers; 6-9 s per job on a shared machine,
# certified B from the cache): about 12 minutes, 15-20 with B built fresh.
name: dynamics_drives
output: ../results/dynamics_drives
seeds: [0]
scenes:
  - {file: scenes/default.yaml, name: default_L64, set: {grid.L: 64, safety: certified}}
  - {file: scenes/default.yaml, name: default_L128, set: {grid.L: 128, safety: certified}}
  - {file: scenes/narrow.yaml, name: narrow_L64, set: {grid.L: 64, safety: certified}}
  - {file: scenes/narrow.yaml, name: narrow_L128, set: {grid.L: 128, safety: certified}}
  - {file: scenes/two_rod.yaml, name: two_rod_L64, set: {grid.L: 64, safety: certified}}
  - {file: scenes/two_rod.yaml, name: two_rod_L128, set: {grid.L: 128, safety: certified}}
sweep:
  drives:
    - {amax: 0.1}
    - {amax: 0.5}
    - {amax: 2.0}
    - {amax: 0.1, jmax: 1.0}
    - {amax: 0.1, jmax: 5.0}
    - {amax: 0.5, jmax: 1.0}
    - {amax: 0.5, jmax: 5.0}
seeders:
  - {name: clear, n: 3}
  - {name: wave, n: 1}
  - {name: turn_wavefront, n: 1}
refiners:
  - []
  - [fir]
  - [fir, casadi_time]
  - [blend]
executor: {kind: processes, workers: 2}
time_limit: 600
