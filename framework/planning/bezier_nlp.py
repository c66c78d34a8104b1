"""Piece times of a Bezier corridor curve from one nonlinear programme on IPOPT (docs/gcs.md).

The programme of ``framework.planning.bezier_corridor`` with the times ``h`` free: control
points ``P`` and times together, minimise ``sum(h)`` subject to the box bounds, one point per
join, the velocity bounds ``|n dP| <= v h`` (linear), the acceleration bounds
``|n (n - 1) d2P| <= a h^2`` and C1 across joins ``(P_in - P_i,n-1) h_i+1 = (P_i+1,1 - P_i+1,0)
h_i`` (both non-convex). IPOPT (through CasADi, exact Hessians) answers locally; started from
the bisection's feasible curve it converges in tens of iterations, about ten times faster
than Drake's SNOPT on the same programme (``framework.planning.drake_times``). Only its times
are used: the linear programme then finds the curve for them (``bezier_corridor.scale_up``),
so IPOPT's tolerances never reach the result.

CasADi is imported inside the function (an optional extra).
"""

from __future__ import annotations

import numpy as np

from framework.planning.bezier_corridor import Corridor, difference_rows


def _casadi_sparse(M):  # scipy sparse -> casadi.DM (casadi is optional: no annotation)
    import casadi as ca  # optional extra

    M = M.tocsc()
    sp = ca.Sparsity(M.shape[0], M.shape[1], M.indptr.tolist(), M.indices.tolist())
    return ca.DM(sp, M.data.tolist())


def _selector(rows: int, per: int, N: int):
    """``(rows, N)`` 0/1 matrix that repeats each of ``N`` times ``per`` times."""
    from scipy import sparse

    r = np.arange(rows)
    return sparse.csr_matrix((np.ones(rows), (r, r // per)), shape=(rows, N))


def ipopt_times(cor: Corridor, v: float, a: float, init: tuple[np.ndarray, np.ndarray],
                max_iter: int = 100, tol: float = 1e-6,
                options: dict | None = None) -> tuple[np.ndarray | None, str]:
    """Times ``(N,)`` of a rest-to-rest curve through the corridor's pieces (index units,
    limits ``v``, ``a``), IPOPT started from ``init = (control points (N, n + 1, m), times
    (N,))``; ``(None, reason)`` when IPOPT ends without a point (its last point is proposed
    at the iteration limit too: the caller's linear programme checks and scales it).
    ``options`` are further IPOPT options; the ones that matter are set here:
    ``mu_strategy: adaptive`` (17-20 iterations where the monotone default took 50-60, to
    the same times), ``warm_start_init_point``, ``tol`` and ``max_iter`` (docs/gcs.md)."""
    import casadi as ca  # optional extra

    n, m, N = cor.order, cor.m, len(cor.seq)
    nv = N * (n + 1) * m
    x, h = ca.SX.sym("x", nv), ca.SX.sym("h", N)
    D1, D2 = _casadi_sparse(difference_rows(cor, 1) * n), _casadi_sparse(difference_rows(cor, 2) * (n * (n - 1)))
    hv = ca.mtimes(_casadi_sparse(_selector(N * n * m, n * m, N)), h)
    ha = ca.mtimes(_casadi_sparse(_selector(N * (n - 1) * m, (n - 1) * m, N)), h)
    vel, acc = ca.mtimes(D1, x), ca.mtimes(D2, x)
    g = [vel - v * hv, vel + v * hv, acc - a * ha**2, acc + a * ha**2]
    inf = np.inf
    lbg = [np.full(hv.shape[0], -inf), np.zeros(hv.shape[0]), np.full(ha.shape[0], -inf), np.zeros(ha.shape[0])]
    ubg = [np.zeros(hv.shape[0]), np.full(hv.shape[0], inf), np.zeros(ha.shape[0]), np.full(ha.shape[0], inf)]
    if N > 1:
        i, d = (arr.ravel() for arr in np.meshgrid(np.arange(N - 1), np.arange(m), indexing="ij"))
        end_d = x[cor.var(i, n, d).tolist()] - x[cor.var(i, n - 1, d).tolist()]
        start_d = x[cor.var(i + 1, 1, d).tolist()] - x[cor.var(i + 1, 0, d).tolist()]
        g.append(end_d * h[(i + 1).tolist()] - start_d * h[i.tolist()])
        g.append(x[cor.var(i, n, d).tolist()] - x[cor.var(i + 1, 0, d).tolist()])
        lbg += [np.zeros(len(i)), np.zeros(len(i))]
        ubg += [np.zeros(len(i)), np.zeros(len(i))]
    if len(cor.cross):  # sign * n (P_in - P_i,n-1)_d >= cross_speed * h_i
        i, d, sg = cor.cross.T
        g.append(ca.DM(sg * n) * (x[cor.var(i, n, d).tolist()] - x[cor.var(i, n - 1, d).tolist()])
                 - cor.cross_speed * h[i.tolist()])
        lbg.append(np.zeros(len(i)))
        ubg.append(np.full(len(i), inf))
    ctrl0, h0 = init
    lo, hi = cor.bounds()
    opts = {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(max_iter),
                                            "tol": float(tol), "mu_strategy": "adaptive",
                                            "warm_start_init_point": "yes", **(options or {})}}
    solver = ca.nlpsol("bezier_times", "ipopt", {"x": ca.vertcat(x, h), "f": ca.sum1(h), "g": ca.vertcat(*g)}, opts)
    hmin = 1e-3 * float(np.min(h0))
    res = solver(x0=np.concatenate([np.clip(np.ravel(ctrl0), lo, np.maximum(lo, hi)), h0]),
                 lbx=np.concatenate([lo, np.full(N, hmin)]), ubx=np.concatenate([np.maximum(lo, hi), np.full(N, inf)]),
                 lbg=np.concatenate(lbg), ubg=np.concatenate(ubg))
    status = solver.stats().get("return_status", "?")
    out = np.asarray(res["x"]).ravel()[nv:]
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Maximum_Iterations_Exceeded"):
        return None, f"IPOPT ended with {status}"
    if not np.all(out > 0):
        return None, "IPOPT: a piece of non-positive time"
    return out, f"IPOPT ({status}, {solver.stats().get('iter_count', '?')} iterations)"
