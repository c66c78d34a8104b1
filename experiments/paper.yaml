# tripod run experiments/paper.yaml  ->  results/paper/
# The paper's Table 1 and Figs. 2-6, 9, 10, and every seeder x refiner pipeline on the
# default scene. The scenes' numbers are ours: the paper gives none.
name: paper
output: ../results/paper
seeds: [0, 1]
scenes:
  - {file: scenes/default.yaml, set: {grid.L: 64}}
seeders:
  - {name: wave, n: 3}
  - {name: prm, n: 3}
  - {name: genetic, n: 3}
  - {name: swarm, n: 3}
  - {name: decomposition, n: 3}
  # OMPL's optimal planners as peers (off-grid paths, wall-time budget: not deterministic)
  - {name: ompl_rrtstar, n: 1, params: {time_limit: 0.5}}
  - {name: ompl_bitstar, n: 1, params: {time_limit: 0.5}}
  - {name: ompl_aorrtc, n: 1, params: {time_limit: 0.5}}
  - {name: ompl_prmstar, n: 1, params: {time_limit: 0.5}}
refiners:
  - []
  - [discrete_local]
  - [discrete_local, casadi]
executor: {kind: processes, workers: 2}
time_limit: 120
paper:
  scene: scenes/default.yaml      # Figs. 2-4 (the 3-RPR workspace and the workpiece)
  L: 64
  table1: scenes/table1.yaml      # Table 1, Figs. 9-10 (two drives)
  family: {name: swarm, n: 12, params: {iterations: 1, particles: 12}}   # barely optimised: random polylines
  refiner: {name: discrete_local}
  seed: 0
