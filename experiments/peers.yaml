# tripod run experiments/peers.yaml  ->  results/peers/   (then: python experiments/peers_report.py results/peers)
# Our pipelines and OMPL's asymptotically optimal planners, measured in one run on
# the same B, objective, safety check and bound. Peers plan for a wall-time budget (1, 5,
# 30 s; one run = one fresh process, n = 1), so their rows are not deterministic. Every
# seeder goes through every pipeline: the peers' "none" rows are OMPL as it comes, their
# refined rows show what our refiners make of a peer's path.
# About 25 min with 2 workers (the peers' budgets dominate: 4 x 36 s x 3 seeds x 3 scenes).
name: peers
output: ../results/peers
seeds: [0, 1, 2]
scenes:
  - {file: scenes/default.yaml, name: default_L64, set: {grid.L: 64}}
  - {file: scenes/default.yaml, name: default_L128, set: {grid.L: 128}}
  - {file: scenes/narrow.yaml, name: narrow_L128, set: {grid.L: 128}}
seeders:
  - {name: wave, n: 5}
  - {name: prm, n: 5}
  - {name: genetic, n: 5}
  - {name: swarm, n: 5}
  - {name: decomposition, n: 5}
  - {name: ompl_rrtstar, n: 1, label: ompl_rrtstar_1s, params: {time_limit: 1}}
  - {name: ompl_rrtstar, n: 1, label: ompl_rrtstar_5s, params: {time_limit: 5}}
  - {name: ompl_rrtstar, n: 1, label: ompl_rrtstar_30s, params: {time_limit: 30}}
  - {name: ompl_bitstar, n: 1, label: ompl_bitstar_1s, params: {time_limit: 1}}
  - {name: ompl_bitstar, n: 1, label: ompl_bitstar_5s, params: {time_limit: 5}}
  - {name: ompl_bitstar, n: 1, label: ompl_bitstar_30s, params: {time_limit: 30}}
  - {name: ompl_prmstar, n: 1, label: ompl_prmstar_1s, params: {time_limit: 1}}
  - {name: ompl_prmstar, n: 1, label: ompl_prmstar_5s, params: {time_limit: 5}}
  - {name: ompl_prmstar, n: 1, label: ompl_prmstar_30s, params: {time_limit: 30}}
  - {name: ompl_aorrtc, n: 1, label: ompl_aorrtc_1s, params: {time_limit: 1}}
  - {name: ompl_aorrtc, n: 1, label: ompl_aorrtc_5s, params: {time_limit: 5}}
  - {name: ompl_aorrtc, n: 1, label: ompl_aorrtc_30s, params: {time_limit: 30}}
refiners:
  - []
  - [discrete_local]
  - [discrete_local, casadi]
executor: {kind: processes, workers: 2}
time_limit: 400
