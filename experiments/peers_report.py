"""Regenerate the peers report from a results folder of ``experiments/peers.yaml``.

    python experiments/peers_report.py results/peers

Writes peers.md, peers_methods.csv, peers_ratio.csv, peers_runs.csv and
figures/peers_gap_vs_time.png, figures/peers_cost_progress.png (see framework.report.figures.peers).
"""

from framework.report.figures.peers import main

if __name__ == "__main__":
    raise SystemExit(main())
