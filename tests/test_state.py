"""No module-level mutable state (docs/architecture.md, "State"): caches live on the object
whose lifetime they share (a ``Workpiece``, a ``Space``, a ``GridResult``), or are bounded.

The scan reads every module of ``framework/``, ``seeders/`` and ``optimisers/`` (ast) and finds
module-level containers ({} [] dict() list() set() defaultdict() WeakKeyDictionary() ...).
One the code never mutates is a constant; one it mutates is state and must be in ``ALLOWED``
with the reason it may exist, and no other module may read it. An unbounded ``functools.cache``
is allowed only on functions whose arguments come from a finite set (no arguments, or ``str``
names such as a kernel's).
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from framework.model.mechanisms import Planar3RPR
from framework.model.workpiece import SHARED_DIGESTS, Workpiece, rasterize_shapes
from framework.space import grid as G
from framework.space.certified.build import fine_distance, workpiece_args
from framework.space.config_space import Space

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("framework", "seeders", "optimisers")

#: (module, name) -> why this module-level state may exist
ALLOWED = {
    ("framework.base.isolation", "_LIVE"): "the child process groups alive now, for the signal "
    "handlers (process-wide by nature; a group leaves when it ends)",
    ("framework.base.isolation", "_STATE"): "the signal handlers' state: a fixed set of keys",
    ("framework.experiment.executors", "_WARMED"): "per-process flags: the kinds of job warmed",
    ("framework.experiment.executors", "_WORKER_PROBLEMS"): "a Dask worker's problems, at most "
    "WORKER_PROBLEMS of them (the most recently used)",
    ("framework.planning.paths", "_WARM"): "per-process flag: the path kernels loaded",
    ("framework.problem.definition", "_WAVEFRONT_WARM"): "per-process flag: the wavefront kernels "
    "loaded",
    ("framework.space.grid", "_WARM"): "per-process flags: the mechanism kinds warmed",
    ("framework.space.certified.build", "_WARM"): "per-process flag: the box kernels loaded",
}

MUTABLE_CALLS = {"dict", "list", "set", "defaultdict", "OrderedDict", "Counter", "deque",
                 "WeakKeyDictionary", "WeakValueDictionary", "WeakSet"}
MUTATORS = {"append", "extend", "insert", "add", "update", "setdefault", "pop", "popitem", "clear",
            "remove", "discard", "sort", "reverse", "move_to_end", "appendleft", "__setitem__"}


def _is_mutable(node: ast.expr) -> bool:
    if isinstance(node, ast.Dict | ast.List | ast.Set | ast.DictComp | ast.ListComp | ast.SetComp):
        return True
    if isinstance(node, ast.Call):
        f = node.func
        return (f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)) in MUTABLE_CALLS
    return False


def module_containers(tree: ast.Module) -> dict[str, int]:
    """Names bound at module level to a mutable container, with their line."""
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign | ast.AnnAssign) and node.value is not None and _is_mutable(node.value):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                if isinstance(t, ast.Name) and t.id != "__all__":
                    out[t.id] = node.lineno
    return out


def mutated_names(tree: ast.Module) -> set[str]:
    """Names the module mutates: ``X.append(...)``, ``X[k] = v``, ``del X[k]``, ``X += ...``,
    ``X[:] = ...``, or declares ``global``."""
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr in MUTATORS:
            if isinstance(node.func.value, ast.Name):
                out.add(node.func.value.id)
        elif isinstance(node, ast.Subscript) and isinstance(node.ctx, ast.Store | ast.Del):
            if isinstance(node.value, ast.Name):
                out.add(node.value.id)
        elif isinstance(node, ast.AugAssign) and isinstance(node.target, ast.Name):
            out.add(node.target.id)
        elif isinstance(node, ast.Global):
            out.update(node.names)
    return out


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, ast.Module]:
    return {_module_name(p): ast.parse(p.read_text(), str(p))
            for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def state_problems(modules: dict[str, ast.Module], allowed: dict) -> list[str]:
    """Every module-level container that is mutated and not allowed, every allowed one another
    module reads, and every stale entry of ``allowed``."""
    bad: list[str] = []
    state: dict[tuple[str, str], int] = {}
    for mod, tree in modules.items():
        mutated = mutated_names(tree)
        for name, line in module_containers(tree).items():
            if name in mutated:
                state[(mod, name)] = line
                if (mod, name) not in allowed:
                    bad.append(f"{mod}:{line}: module-level state '{name}' (move it onto its object or bound it)")
    for other, tree in modules.items():
        aliases = _module_aliases(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                hits = [(node.module, a.name) for a in node.names]
            elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name | ast.Attribute):
                hits = [(aliases.get(ast.unparse(node.value), ast.unparse(node.value)), node.attr)]
            else:
                continue
            bad += [f"{other}: reads {mod}.{name}, module-level state of another module"
                    for mod, name in hits if (mod, name) in state and mod != other]
    bad += [f"ALLOWED names {mod}.{name}, which is no longer module-level state"
            for mod, name in allowed if (mod, name) not in state]
    return bad


def _module_aliases(tree: ast.Module) -> dict[str, str]:
    """Local names of imported modules: ``import a.b as c`` and ``from a import b as c``."""
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update({a.asname or a.name: a.name for a in node.names})
        elif isinstance(node, ast.ImportFrom) and node.module:
            out.update({a.asname or a.name: f"{node.module}.{a.name}" for a in node.names})
    return out


def unbounded_caches(modules: dict[str, ast.Module]) -> list[str]:
    """``functools.cache`` / ``lru_cache(maxsize=None)`` on a function taking anything but ``str``."""
    bad = []
    for mod, tree in modules.items():
        for node in ast.walk(tree):
            if not isinstance(node, ast.FunctionDef):
                continue
            for d in node.decorator_list:
                src = ast.unparse(d)
                unbounded = src in ("cache", "functools.cache", "lru_cache", "functools.lru_cache") or (
                    isinstance(d, ast.Call) and "lru_cache" in ast.unparse(d.func)
                    and any(k.arg == "maxsize" and ast.unparse(k.value) == "None" for k in d.keywords))
                args = node.args.posonlyargs + node.args.args + node.args.kwonlyargs
                finite = all(a.annotation is not None and ast.unparse(a.annotation) == "str" for a in args)
                if unbounded and not (finite and node.args.vararg is None and node.args.kwarg is None):
                    bad.append(f"{mod}:{node.lineno}: unbounded @{src} on {node.name}() with non-str arguments")
    return bad


# --- the scan ---------------------------------------------------------------------------------


def test_no_module_level_state_outside_the_allow_list():
    modules = _modules()
    assert len(modules) > 100  # the scan sees the packages
    assert state_problems(modules, ALLOWED) == []
    assert unbounded_caches(modules) == []


def test_the_scan_finds_caches_and_readers_and_keeps_constants():
    src = {
        "pkg.a": "_CACHE = {}\nNAMES = ['x', 'y']\nLAST: dict = dict()\n"
                 "def f(k):\n    _CACHE[k] = 1\n    LAST.update(k=k)\n    return NAMES[0]\n",
        "pkg.b": "from pkg import a\nfrom pkg.a import _CACHE\ndef g():\n    return a.LAST\n",
        "pkg.c": "import functools\n@functools.cache\ndef h(x: 'np.ndarray'):\n    return x\n"
                 "@functools.cache\ndef k(name: str):\n    return name\n"
                 "@functools.lru_cache(maxsize=8)\ndef m(x):\n    return x\n"
                 "_FLAG = []\ndef warm():\n    _FLAG[:] = [True]\n",
    }
    modules = {k: ast.parse(v) for k, v in src.items()}
    found = state_problems(modules, {("pkg.c", "_FLAG"): "a flag", ("pkg.c", "_GONE"): "stale"})
    assert any("pkg.a:1: module-level state '_CACHE'" in s for s in found)
    assert any("pkg.a:3: module-level state 'LAST'" in s for s in found)
    assert not any("NAMES" in s for s in found)  # never mutated: a constant
    assert any("pkg.b: reads pkg.a._CACHE" in s for s in found)
    assert any("pkg.b: reads pkg.a.LAST" in s for s in found)
    assert any("pkg.c._GONE" in s for s in found) and not any("_FLAG" in s for s in found)
    caches = unbounded_caches(modules)
    assert len(caches) == 1 and "h()" in caches[0]


# --- the caches on their objects ---------------------------------------------------------------


def _workpiece(shapes: list[dict], size: int = 64) -> Workpiece:
    ext = (-0.6, 0.6, -0.6, 0.6)
    return Workpiece(rasterize_shapes(shapes, ext, (size, size)), ext)


SCENES = [
    ([{"disc": [0.05, 0.1, 0.12]}], 0.03),
    ([{"rect": [-0.3, -0.1, -0.2, 0.25]}, {"disc": [0.25, -0.15, 0.08]}], 0.05),
    ([{"polygon": [[-0.2, -0.3], [0.3, -0.25], [0.0, 0.2]]}], 0.02),
]


@pytest.mark.parametrize("shapes,R", SCENES)
def test_a_second_build_at_another_L_reuses_the_workpiece_distance_transform(shapes, R):
    wp, mech = _workpiece(shapes), Planar3RPR()
    key = ("padded_distance", float(R))
    assert key not in wp.cache
    first = G.build_grid(mech, 10, wp, R, use_cache=False)
    D = wp.cache[key]
    second = G.build_grid(mech, 14, wp, R, use_cache=False)
    assert wp.cache[key] is D  # the same arrays, not a second transform
    # the cells are those of a workpiece that never saw a build (and of the reference)
    for gr, L in ((first, 10), (second, 14)):
        fresh, _ = G.build_free(mech, gr.grid, _workpiece(shapes), R)
        ref, _ = G.faithful_free(mech, gr.grid, wp, R)
        assert np.array_equal(gr.free, fresh) and np.array_equal(gr.free, ref)
        assert gr.meta["build"]["cells"] == (L + 1) ** 3 == gr.free.size


def test_workpieces_of_one_scene_share_their_derived_arrays_and_the_sharing_is_bounded():
    shapes, R = SCENES[1]
    a, b = _workpiece(shapes), _workpiece(shapes)  # two problems' workpieces, equal pixels
    assert a is not b and a.cache is b.cache
    Da, pad = fine_distance(a, R)
    assert fine_distance(b, R)[0] is Da and fine_distance(a, R + 0.01)[0] is not Da
    tables = workpiece_args(b, R)[0]
    assert workpiece_args(a, R)[0] is tables and tables.dtype == np.int64
    assert _workpiece(SCENES[0][0]).cache is not a.cache  # other pixels, other values
    # after SHARED_DIGESTS other workpieces, a new one of a's pixels starts empty; a keeps its own
    others = [_workpiece([{"disc": [0.0, 0.0, 0.05 + 0.02 * k]}]) for k in range(SHARED_DIGESTS)]
    assert len({o.digest() for o in others} | {a.digest()}) == SHARED_DIGESTS + 1
    for o in others:
        assert o.cache == {}
    c = _workpiece(shapes)
    assert c.cache == {} and fine_distance(a, R)[0] is Da
    D2, pad2 = fine_distance(c, R)
    assert D2 is not Da and pad2 == pad and np.array_equal(D2, Da)


def test_build_info_is_on_the_grid_result_and_survives_the_disk_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TRIPOD_CACHE", str(tmp_path))
    shapes, R = SCENES[0]
    mech = Planar3RPR()
    built = G.build_grid(mech, 12, _workpiece(shapes), R)
    loaded = G.build_grid(mech, 12, _workpiece(shapes), R)
    assert not built.cached and loaded.cached
    info = built.meta["build"]
    assert info["builder"] == "build_3rpr" and info["cells"] == 13**3
    assert 0 <= info["reference_cells"] <= info["cells"]
    assert loaded.meta["build"] == info and np.array_equal(loaded.free, built.free)
    free, pc, info2 = G.build_cells(mech, built.grid, _workpiece(shapes), R)
    assert info2 == info and pc == built.pose_counts and np.array_equal(free, built.free)
    assert not hasattr(G, "LAST_BUILD")


def test_a_space_keeps_its_own_cache_and_with_free_starts_another():
    mech = Planar3RPR()
    gr = G.build_grid(mech, 8, None, 0.0, use_cache=False)
    space = Space(mech, gr.grid, gr.free, None, 0.0, gr)
    space.cache["field"] = object()
    assert space.cache["field"] is space.cache["field"]
    closed = gr.free.copy()
    closed[0] = False
    other = space.with_free(closed)
    assert other.cache == {} and "field" in space.cache


def test_a_dask_worker_keeps_only_its_most_recent_problems(tmp_path):
    import textwrap

    from framework.experiment import executors as ex
    from framework.experiment import load_sweep
    from framework.experiment.jobs import expand

    from .conftest import TWO_LINK

    Ls = list(range(8, 9 + ex.WORKER_PROBLEMS + 1))
    p = tmp_path / "sweep.yaml"
    p.write_text(textwrap.dedent(f"""
    name: t
    output: out
    seeds: [0]
    scenes: [{TWO_LINK}]
    seeders: [{{name: wave, n: 1}}]
    refiners: [[]]
    sweep: {{grid.L: {Ls}}}
    """))
    jobs = sorted(expand(load_sweep(p)), key=lambda j: j.swept["grid.L"])
    assert len({j.problem_key for j in jobs}) == len(Ls) > ex.WORKER_PROBLEMS
    ex._WORKER_PROBLEMS.clear()
    first = ex._worker_problem(jobs[0])
    assert ex._worker_problem(jobs[0]) is first  # kept: not built again
    for j in jobs[1:]:
        prob = ex._worker_problem(j)
        assert prob.grid.L == j.swept["grid.L"] and prob.free.shape == (prob.grid.L + 1,) * prob.m
        assert len(ex._WORKER_PROBLEMS) <= ex.WORKER_PROBLEMS
    assert list(ex._WORKER_PROBLEMS) == [j.problem_key for j in jobs[-ex.WORKER_PROBLEMS:]]
    again = ex._worker_problem(jobs[0])  # evicted long ago: built again, equal cells
    assert again is not first and np.array_equal(again.free, first.free)
    ex._WORKER_PROBLEMS.clear()


def test_a_pickled_problem_leaves_its_caches_behind():
    import pickle

    shapes, R = SCENES[2]
    wp, mech = _workpiece(shapes), Planar3RPR()
    gr = G.build_grid(mech, 8, wp, R, use_cache=False)
    space = Space(mech, gr.grid, gr.free, wp, R, gr)
    space.cache["field"] = lambda: None  # not picklable: must not travel
    D = wp.cache[("padded_distance", float(R))][0]
    back = pickle.loads(pickle.dumps(space))
    assert "cache" not in back.__dict__ and "cache" not in back.workpiece.__dict__
    assert back.cache == {} and np.array_equal(back.free, space.free)
    assert back.workpiece.digest() == wp.digest()
    assert back.workpiece.cache[("padded_distance", float(R))][0] is D  # this process: its digest's
