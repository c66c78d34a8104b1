# tripod run experiments/dynamics_fir.yaml  ->  results/dynamics_fir/
# The FIR-filtered motion (refiner `fir`, docs/dynamics.md "FIR-filtered motion") on the groups
# of experiments/dynamics.yaml: the default, narrow and two-rod scenes at L = 64 and 128 on
# certified B, amax in {0.1, 0.5, 2.0} (vmax 0.05), 3 seeds. `fir` times the path it is given,
# so every seeder's path is measured: one trajectory per seeder and seed, and the seeder
# `clear` (wall-avoiding paths made for fir, docs/duration_refiners.md) with one path per wall
# weight (0, 0.05, 0.25); its best row is what fir gave when it planned those paths itself.
# `fir` runs alone and after the paper's discrete local optimiser, beside the seeds as they
# are. A separate sweep so that results/dynamics (hours of gcs_corridor) stays as it ran.
name: dynamics_fir
output: ../results/dynamics_fir
seeds: [0, 1, 2]
scenes:
  - {file: scenes/default.yaml, name: default_L64, set: {grid.L: 64, safety: certified}}
  - {file: scenes/default.yaml, name: default_L128, set: {grid.L: 128, safety: certified}}
  - {file: scenes/narrow.yaml, name: narrow_L64, set: {grid.L: 64, safety: certified}}
  - {file: scenes/narrow.yaml, name: narrow_L128, set: {grid.L: 128, safety: certified}}
  - {file: scenes/two_rod.yaml, name: two_rod_L64, set: {grid.L: 64, safety: certified}}
  - {file: scenes/two_rod.yaml, name: two_rod_L128, set: {grid.L: 128, safety: certified}}
sweep:
  drives.amax: [0.1, 0.5, 2.0]
seeders:
  - {name: wave, n: 1}
  - {name: prm, n: 1}
  - {name: genetic, n: 1}
  - {name: swarm, n: 1}
  - {name: decomposition, n: 1}
  - {name: clear, n: 3}
refiners:
  - []
  - [fir]
  - [discrete_local, fir]
executor: {kind: processes, workers: 2}
time_limit: 600
