# tripod run experiments/dynamics.yaml  ->  results/dynamics/
# Real drives (docs/dynamics.md): every seeder x pipeline under an acceleration limit, on the
# default, narrow and two-rod scenes at L = 64 and 128, amax in {0.1, 0.5, 2.0} (vmax 0.05),
# 3 seeds (one trajectory per seeder and seed). The seeder turn_wavefront plans the fastest
# grid path when the drives rest at every corner (docs/duration_refiners.md: a planner, so a
# seeder). Pipelines: the seeds as they are, the paper's discrete local optimiser, and the
# refiners whose objective is the duration: blend (corners replaced by safe Bezier blends,
# timed by TOPP-RA) and gcs_corridor (time-optimal cubic Bezier pieces in a corridor of
# allowed boxes; pip install -e '.[gcs]'), alone and after discrete_local.
# B is certified (safety: certified, docs/certified.md): every segment-safe path is then
# continuously safe, so no row dips below R between the cells. Rows report duration_dynamic, duration_bound and
# gap_dynamic = duration_dynamic / duration_bound - 1 beside the paper's measures, so each
# method can be ranked under both.
name: dynamics
output: ../results/dynamics
seeds: [0, 1, 2]
scenes:
  - {file: scenes/default.yaml, name: default_L64, set: {grid.L: 64, safety: certified}}
  - {file: scenes/default.yaml, name: default_L128, set: {grid.L: 128, safety: certified}}
  - {file: scenes/narrow.yaml, name: narrow_L64, set: {grid.L: 64, safety: certified}}
  - {file: scenes/two_rod.yaml, name: two_rod_L64, set: {grid.L: 64, safety: certified}}
  - {file: scenes/two_rod.yaml, name: two_rod_L128, set: {grid.L: 128, safety: certified}}
  - {file: scenes/narrow.yaml, name: narrow_L128, set: {grid.L: 128, safety: certified}}
sweep:
  drives.amax: [0.1, 0.5, 2.0]
seeders:
  - {name: wave, n: 1}
  - {name: prm, n: 1}
  - {name: genetic, n: 1}
  - {name: swarm, n: 1}
  - {name: decomposition, n: 1}
  - {name: turn_wavefront, n: 1}
refiners:
  - []
  - [discrete_local]
  - [blend]
  - [discrete_local, blend]
  - [gcs_corridor]
  - [discrete_local, gcs_corridor]
executor: {kind: processes, workers: 2}
time_limit: 600
