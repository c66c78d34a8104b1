"""Draws docs/architecture.png: the layers of pyproject's import-linter contract, bottom to
top, and the imports between them counted from the code (grimp). Run from the repository root:
``python docs/architecture.py``."""

from __future__ import annotations

import collections
import tomllib
from pathlib import Path

import grimp
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def contract() -> tuple[list[str], list[list[str]]]:
    """The root packages and the layers (top first), each a list of sibling packages."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    layers = next(c for c in cfg["contracts"] if c["type"] == "layers")["layers"]
    return cfg["root_packages"], [[p.strip() for p in layer.split("|")] for layer in layers]


def layer_edges(roots: list[str], layers: list[list[str]]) -> collections.Counter:
    """Module-level imports between packages of different layers, counted per package pair."""
    graph = grimp.build_graph(*roots)
    packages = [p for layer in layers for p in layer]

    def owner(mod: str) -> str | None:
        best = [p for p in packages if mod == p or mod.startswith(p + ".")]
        return max(best, key=len) if best else None

    edges: collections.Counter = collections.Counter()
    for mod in graph.modules:
        a = owner(mod)
        for dep in graph.find_modules_directly_imported_by(mod):
            b = owner(dep)
            if a and b and a != b:
                edges[(a, b)] += 1
    return edges


def draw(out: Path) -> Path:
    roots, layers = contract()
    edges = layer_edges(roots, layers)
    pos: dict[str, tuple[float, float]] = {}
    n = len(layers)
    for row, layer in enumerate(layers):
        y = n - 1 - row
        for k, pkg in enumerate(layer):
            pos[pkg] = ((k + 0.5) / len(layer) * 8.0, y * 1.2)
    fig, ax = plt.subplots(figsize=(9, 1.0 + 1.2 * n))
    for pkg, (x, y) in pos.items():
        ax.add_patch(FancyBboxPatch((x - 1.2, y - 0.3), 2.4, 0.6, boxstyle="round,pad=0.05",
                                    fc="#e8f0fe", ec="#3367d6"))
        ax.text(x, y, pkg.removeprefix("framework."), ha="center", va="center", fontsize=10)
    for (a, b), count in edges.items():
        (xa, ya), (xb, yb) = pos[a], pos[b]
        ax.add_patch(FancyArrowPatch((xa, ya - 0.3), (xb, yb + 0.3), arrowstyle="-|>",
                                     mutation_scale=10, lw=0.4 + 0.15 * min(count, 20) ** 0.5,
                                     color="#5f6368", alpha=0.6, connectionstyle="arc3,rad=0.08"))
    ax.set_xlim(-1.5, 9.5)
    ax.set_ylim(-0.8, 1.2 * n - 0.4)
    ax.axis("off")
    ax.set_title("tripod's layers (top imports bottom; arrows: imports counted from the code)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


if __name__ == "__main__":
    print(draw(ROOT / "docs" / "architecture.png"))
