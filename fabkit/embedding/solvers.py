"""Minimisers of the embedding energy: L-BFGS, the paper's gradient descent and damped dynamics.

Every solver has the signature ``solver(energy, x0, free, stop, *, floor_z,
report, **options) -> SolveResult`` and is listed in :data:`SOLVERS`:

* ``lbfgs``: limited-memory BFGS in numpy with a backtracking line search,
  the floor kept by projection;
* ``lbfgs_scipy``: scipy's L-BFGS-B on the free coordinates, the floor as a bound;
* ``gradient_descent``: the paper's fixed step ``x <- x - eta grad E``;
* ``dynamics``: the paper's damped second-order dynamics (heavy ball:
  ``v <- mu v - eta grad E``, ``x <- x + v``).

The two fixed-step methods project onto ``z >= floor_z`` after every step.
All of them stop by :class:`Stop`: relative edge residual within tolerance,
an iteration budget or a deadline, and say which. With ``Stop.settle`` the
residual alone is not enough: L-BFGS and the fixed-step methods then go on
until the energy has stopped falling too (``Stop.settled``), so that loads
such as gravity, which the residual does not see, have acted in full.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from fabkit.embedding.energy import Energy, dot
from fabkit.embedding.quality import relative_residual, rms_max

#: report(iteration, energy, rms, max) -> None
Report = Callable[[int, float, float, float], None]


@dataclass
class Stop:
    """When a solve ends.

    Attributes
    ----------
    edges : (e, 2) int64
        Springs whose relative residual is checked.
    rest : (e,) float64, hyperbolic units
    rms, max : float
        Residual tolerances (relative).
    max_iterations : int
    deadline : float
        ``time.monotonic()`` value after which the solve stops.
    check_every : int
        Iterations between residual checks of the fixed-step solvers.
    plateau : int
        L-BFGS stops as ``stalled`` when the residual rms has not fallen by
        1 % within this many iterations: a coarse mesh whose bending or
        repulsion keeps it above tolerance then ends instead of running
        to the time limit.
    settle : bool
        Also require a minimum of the energy: once the residual is within
        tolerance, keep minimising until :meth:`settled`.
    settle_rtol : float
        Settled when the energy fell by less than this fraction of its size
        (the sum of its terms' absolute values, see
        :attr:`fabkit.embedding.energy.Energy.magnitude`) over the last
        :attr:`settle_window` iterations.
    settle_window : int
        Iterations over which the energy decrease is measured.
    """

    edges: np.ndarray
    rest: np.ndarray
    rms: float
    max: float
    max_iterations: int
    deadline: float = float("inf")
    check_every: int = 10
    plateau: int = 1000
    settle: bool = False
    settle_rtol: float = 1e-7
    settle_window: int = 100

    def settled(self, energies: list, magnitude: float) -> bool:
        """Whether the energy has stopped changing (always True without ``settle``).

        ``energies[k]`` is the energy after iteration k, ``magnitude`` the
        size of the last one (sum of its terms' absolute values).
        """
        if not self.settle:
            return True
        w = self.settle_window
        if len(energies) <= w:
            return False
        now, before = energies[-1], energies[-1 - w]
        # abs: the fixed-step dynamics' energy also rises and falls while it still swings
        return abs(before - now) <= self.settle_rtol * max(magnitude, abs(now))

    def residual(self, x: np.ndarray) -> tuple[float, float]:
        return rms_max(relative_residual(x, self.edges, self.rest))

    def converged(self, x: np.ndarray) -> tuple[bool, float, float]:
        rms, mx = self.residual(x)
        return (rms <= self.rms and mx <= self.max), rms, mx


@dataclass
class SolveResult:
    x: np.ndarray
    iterations: int
    stop_reason: str
    rms: float
    max: float


def _noreport(i, e, rms, mx) -> None:
    return None


def lbfgs_scipy(
    energy: Energy,
    x0: np.ndarray,
    free: np.ndarray,
    stop: Stop,
    *,
    floor_z: float | None = None,
    report: Report = _noreport,
    memory: int = 20,
    check_every: int = 1,
) -> SolveResult:
    """Minimise with scipy's L-BFGS-B over the free vertices (the floor as a bound).

    Parameters
    ----------
    energy : Energy
    x0 : (n, 3) float64
    free : (f,) int64
        Vertices that move; the others stay at ``x0``.
    stop : Stop
    floor_z : float or None
        Hard lower bound on the free vertices' z.
    memory : int
        L-BFGS history length.
    """
    from scipy.optimize import minimize

    x = np.array(x0, dtype=np.float64, copy=True)
    free = np.asarray(free, dtype=np.int64)
    state: dict[str, Any] = {"it": 0, "E": float("nan"), "reason": "max_iterations", "rms": float("nan"), "max": float("nan")}

    def fun(v: np.ndarray):
        x[free] = v.reshape(-1, 3)
        e, g = energy.value_grad(x)
        state["E"] = e
        return e, g[free].ravel()

    def callback(intermediate_result):
        state["it"] += 1
        if state["it"] % check_every == 0 or state["it"] >= stop.max_iterations:
            x[free] = intermediate_result.x.reshape(-1, 3)
            ok, rms, mx = stop.converged(x)
            state["rms"], state["max"] = rms, mx
            report(state["it"], state["E"], rms, mx)
            if ok:
                state["reason"] = "converged"
                raise StopIteration
        if time.monotonic() > stop.deadline:
            state["reason"] = "time_limit"
            raise StopIteration

    ok, rms, mx = stop.converged(x)
    if ok or len(free) == 0:
        return SolveResult(x, 0, "converged" if ok else "nothing_free", rms, mx)
    bounds = None
    if floor_z is not None:
        lo = np.full((len(free), 3), -np.inf)
        lo[:, 2] = floor_z
        bounds = list(zip(lo.ravel(), np.full(lo.size, np.inf)))
    res = minimize(
        fun,
        x[free].ravel(),
        jac=True,
        method="L-BFGS-B",
        bounds=bounds,
        callback=callback,
        options={"maxiter": int(stop.max_iterations), "maxcor": memory, "ftol": 0.0, "gtol": 0.0, "maxls": 40},
    )
    x[free] = res.x.reshape(-1, 3)
    reason = state["reason"]
    if reason == "max_iterations" and state["it"] < stop.max_iterations:
        reason = "stalled"
    ok, rms, mx = stop.converged(x)
    if ok:
        reason = "converged"
    return SolveResult(x, state["it"], reason, rms, mx)


def _two_loop(g: np.ndarray, S: list, Y: list, gamma: float, h0: Callable[[np.ndarray], np.ndarray] | None = None) -> np.ndarray:
    q = g.copy()
    alphas = []
    for s_, y_ in zip(reversed(S), reversed(Y)):
        rho = 1.0 / dot(y_, s_)
        a = rho * dot(s_, q)
        alphas.append((a, rho))
        q -= a * y_
    if h0 is None:
        q *= gamma
    else:
        q = h0(q)
    for (s_, y_), (a, rho) in zip(zip(S, Y), reversed(alphas)):
        b = rho * dot(y_, q)
        q += (a - b) * s_
    return q


def lbfgs(
    energy: Energy,
    x0: np.ndarray,
    free: np.ndarray,
    stop: Stop,
    *,
    floor_z: float | None = None,
    report: Report = _noreport,
    memory: int = 10,
    max_step: float | None = None,
    precondition: str = "none",
    refresh: int = 20,
) -> SolveResult:
    """Limited-memory BFGS over the free vertices, with a backtracking (Armijo) line search.

    A numpy implementation (two-loop recursion, O(memory * n) per
    iteration): on these meshes scipy's L-BFGS-B spends more time in its own
    bookkeeping than in the energy. The floor is kept by projecting every
    trial point onto ``z >= floor_z``. While the line search backtracks, its
    trial points are valued on the energy alone
    (:meth:`~fabkit.embedding.energy.Energy.value`) and the gradient is taken
    at the point it accepts; after a step taken as proposed, the next step's
    first trial gets both at once.

    Parameters
    ----------
    energy : Energy
    x0 : (n, 3) float64
    free : (f,) int64
        Vertices that move; the others stay at ``x0``.
    stop : Stop
    floor_z : float or None
    memory : int
        Number of correction pairs kept.
    max_step : float or None, hyperbolic units
        Largest move of any vertex in one step (default: the median rest length of the stop's edges).
    precondition : str
        What each step's inverse Hessian starts from: ``none``, a multiple of
        the identity; ``laplacian``, the springs' Laplacian
        (:func:`spring_laplacian_solver`); ``hessian``, the energy's
        projected Hessian (:func:`hessian_solver`), factored again every
        ``refresh`` iterations.
    refresh : int
    """
    if precondition not in ("none", "laplacian", "hessian"):
        raise ValueError(f"unknown precondition {precondition!r}; expected none, laplacian or hessian")
    x = np.array(x0, dtype=np.float64, copy=True)
    free = np.asarray(free, dtype=np.int64)
    ok, rms, mx = stop.converged(x)
    if len(free) == 0 or (ok and not stop.settle):
        return SolveResult(x, 0, "converged" if ok else "nothing_free", rms, mx)
    cap = float(max_step) if max_step is not None else (float(np.median(stop.rest)) if len(stop.rest) else 1.0)

    def fg(v: np.ndarray) -> tuple[float, np.ndarray]:
        x[free] = v.reshape(-1, 3)
        e, g = energy.value_grad(x)
        return e, g[free].ravel()

    def f_only(v: np.ndarray) -> float:
        x[free] = v.reshape(-1, 3)
        return energy.value(x)

    def project(v: np.ndarray) -> np.ndarray:
        if floor_z is not None:
            z = v[2::3]
            np.maximum(z, floor_z, out=z)
        return v

    v = project(x[free].ravel().copy())
    f, g = fg(v)
    S: list[np.ndarray] = []
    Y: list[np.ndarray] = []
    gamma = 1.0 / lipschitz_estimate(energy, len(x))
    h0 = None
    if precondition == "laplacian":
        h0 = spring_laplacian_solver(energy, len(x), free)
    elif precondition == "hessian":
        h0 = hessian_solver(energy, x, free)
    bounded = any(hasattr(term, "max_step") for term in energy.terms)
    reason = "max_iterations"
    it = 0
    fails = 0
    took_first = True
    best, best_it = rms, 0
    energies = [f]
    while it < stop.max_iterations:
        d = -_two_loop(g, S, Y, gamma, h0)
        slope = dot(g, d)
        if not slope < 0:
            S.clear()
            Y.clear()
            if h0 is None:
                d, slope = -gamma * g, -gamma * dot(g, g)
            else:
                d = -h0(g)
                slope = dot(g, d)
        biggest = float(np.max(np.abs(d)))
        t = min(1.0, cap / biggest) if biggest > 0 else 1.0
        if bounded:
            here, step = x.copy(), np.zeros_like(x)
            here[free], step[free] = v.reshape(-1, 3), d.reshape(-1, 3)
            t = min(t, 0.9 * energy.max_step(here, step, t))
        accepted = False
        both: tuple[float, np.ndarray] | None = None
        for trial in range(30):
            v_new = project(v + t * d)
            if trial == 0 and took_first:
                # the last step was taken as proposed, so this one likely is too: value and gradient at once
                both = fg(v_new)
                f_new = both[0]
            else:
                # backtracking: most of these trials are rejected, and need no gradient
                f_new, both = f_only(v_new), None
            if np.isfinite(f_new) and f_new <= f + 1e-4 * t * slope:
                accepted = True
                break
            t *= 0.5
        if not accepted:
            x[free] = v.reshape(-1, 3)
            if S:
                S.clear()
                Y.clear()
                fails += 1
                if fails <= 3:
                    continue
            reason = "stalled"
            break
        took_first = trial == 0
        f_new, g_new = both if both is not None else fg(v_new)
        s_, y_ = v_new - v, g_new - g
        sy = dot(s_, y_)
        if sy > 1e-12 * np.sqrt(dot(s_, s_) * dot(y_, y_)):
            S.append(s_)
            Y.append(y_)
            if len(S) > memory:
                S.pop(0), Y.pop(0)
            gamma = sy / dot(y_, y_)
        v, f, g = v_new, f_new, g_new
        it += 1
        if precondition == "hessian" and it % refresh == 0:
            h0 = hessian_solver(energy, x, free)
        energies.append(f)
        ok, rms, mx = stop.converged(x)
        report(it, f, rms, mx)
        if ok and stop.settled(energies, energy.magnitude):
            reason = "converged"
            break
        if time.monotonic() > stop.deadline:
            reason = "time_limit"
            break
        if rms < 0.99 * best:
            best, best_it = rms, it
        if not ok and (stop.settled(energies, energy.magnitude) if stop.settle else it - best_it >= stop.plateau):
            # out of tolerance at a minimum of the energy (settling), or where the residual no longer falls
            reason = "stalled"
            break
    x[free] = v.reshape(-1, 3)
    ok, rms, mx = stop.converged(x)
    if ok and reason == "stalled":
        # the line search cannot lower the energy any more: a minimum to rounding, within tolerance
        reason = "converged"
    if ok and not stop.settle:
        reason = "converged"
    return SolveResult(x, it, reason, rms, mx)


def spring_laplacian_solver(energy: Energy, n: int, free: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """``q -> L^-1 q`` for the springs' stiffness Laplacian on the free vertices (the others held).

    ``L = sum_s k_s (e_i - e_j)(e_i - e_j)^T`` is the springs' Hessian where
    they are stretched along their directions, the same for x, y and z (the
    initial Hessian of Liu, Bouaziz and Kavan's quasi-Newton method for
    real-time simulation, 2017). As L-BFGS's initial inverse Hessian it makes
    long, smooth moves of the whole surface (a sheet swinging down under
    gravity) as cheap as local ones, where the scalar ``gamma`` needs
    thousands of iterations. A diagonal of 1e-6 of the mean keeps L
    invertible when nothing is held.

    Parameters
    ----------
    energy : Energy
        Its :class:`~fabkit.embedding.energy.Springs` terms make L.
    n : int
    free : (f,) int64

    Returns
    -------
    callable: (3 f,) float64 (x, y, z per free vertex) -> (3 f,) float64
    """
    from scipy.sparse import coo_matrix, identity
    from scipy.sparse.linalg import splu

    from fabkit.embedding.energy import Springs

    f = len(free)
    where = np.full(n, -1, dtype=np.int64)
    where[free] = np.arange(f)
    rows, cols, vals = [], [], []
    for term in energy.terms:
        if not isinstance(term, Springs):
            continue
        a, b, k = where[term.i], where[term.j], term.stiffness
        for u, w in ((a, b), (b, a)):
            on = u >= 0
            rows.append(u[on])
            cols.append(u[on])
            vals.append(k[on])
            both = on & (w >= 0)
            rows.append(u[both])
            cols.append(w[both])
            vals.append(-k[both])
    if rows:
        L = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(f, f)).tocsc()
    else:
        L = coo_matrix((f, f)).tocsc()
    diag = L.diagonal()
    L = (L + identity(f, format="csc") * (1e-6 * float(diag.mean()) if f and diag.mean() > 0 else 1.0)).tocsc()
    lu = splu(L, permc_spec="COLAMD")

    def solve(q: np.ndarray) -> np.ndarray:
        return lu.solve(np.ascontiguousarray(q.reshape(f, 3))).ravel()

    return solve


def hessian_solver(energy: Energy, x: np.ndarray, free: np.ndarray, regularise: float = 1e-6) -> Callable[[np.ndarray], np.ndarray]:
    """``q -> H^-1 q`` for the energy's positive semi-definite Hessian blocks at ``x`` on the free vertices.

    ``H`` sums :meth:`fabkit.embedding.energy.Energy.hessian_blocks`: the
    springs' Hessian with each compressed spring's transverse part dropped,
    the floor's and the barrier's convex parts (the projected Newton of
    Teran et al. 2005 and of Incremental Potential Contact). Unlike the
    Laplacian (:func:`spring_laplacian_solver`) it knows that a stretched
    spring resists along itself only, so bending the sheet, which gravity
    asks for, is cheap and stretching it is dear. A diagonal of
    ``regularise`` times the mean keeps ``H`` invertible in its null
    directions (rigid motions, a flat sheet's normal).

    Parameters
    ----------
    energy : Energy
    x : (n, 3) float64
    free : (f,) int64
    regularise : float

    Returns
    -------
    callable: (3 f,) float64 (x, y, z per free vertex) -> (3 f,) float64
    """
    from scipy.sparse import coo_matrix, identity
    from scipy.sparse.linalg import splu

    f = len(free)
    where = np.full(len(x), -1, dtype=np.int64)
    where[free] = np.arange(f)
    rows, cols, vals = [], [], []
    lane = np.arange(3)
    for r, c, b in energy.hessian_blocks(x):
        wr, wc = where[r], where[c]
        on = (wr >= 0) & (wc >= 0)
        wr, wc, b = wr[on], wc[on], b[on]
        # block (row a, column b) of vertex pair (r, c) sits at (3 r + a, 3 c + b)
        rows.append(np.broadcast_to(3 * wr[:, None, None] + lane[:, None], b.shape).ravel())
        cols.append(np.broadcast_to(3 * wc[:, None, None] + lane, b.shape).ravel())
        vals.append(b.ravel())
    size = 3 * f
    if rows:
        H = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(size, size)).tocsc()
    else:
        H = coo_matrix((size, size)).tocsc()
    diag = H.diagonal()
    mean = float(diag.mean()) if size and diag.mean() > 0 else 1.0
    H = (H + identity(size, format="csc") * (regularise * mean)).tocsc()
    # H is symmetric positive definite: the minimum degree ordering of H + H^T and every pivot on the
    # diagonal (SuperLU's default threshold pivoting swaps rows at small pivots, and its fill then grows
    # a thousandfold: minutes for one factor of a radius-3 disk, against 0.4 s)
    lu = splu(H, permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True, "DiagPivotThresh": 0.0})

    def solve(q: np.ndarray) -> np.ndarray:
        return lu.solve(np.ascontiguousarray(q))

    return solve


def lipschitz_estimate(energy: Energy, n: int) -> float:
    """Upper bound of the springs' Hessian norm (Gershgorin): 2 max_i sum_j k_ij."""
    from fabkit.embedding.energy import Springs

    deg = np.zeros(n)
    for term in energy.terms:
        if isinstance(term, Springs):
            deg += np.bincount(term.i, weights=term.stiffness, minlength=n)
            deg += np.bincount(term.j, weights=term.stiffness, minlength=n)
    return 2.0 * float(deg.max(initial=1.0))


def _fixed_step(energy, x0, free, stop, floor_z, report, step, momentum) -> SolveResult:
    x = np.array(x0, dtype=np.float64, copy=True)
    free = np.asarray(free, dtype=np.int64)
    eta = (1.0 / lipschitz_estimate(energy, len(x))) if step is None else float(step)
    v = np.zeros((len(free), 3))
    reason = "max_iterations"
    it = 0
    ok, rms, mx = stop.converged(x)
    if ok and not stop.settle:
        return SolveResult(x, 0, "converged", rms, mx)
    energies: list[float] = []
    while it < stop.max_iterations:
        e, g = energy.value_grad(x)
        energies.append(e)
        v = momentum * v - eta * g[free]
        x[free] += v
        if floor_z is not None:
            below = x[free, 2] < floor_z
            if np.any(below):
                rows = free[below]
                x[rows, 2] = floor_z
                v[below, 2] = 0.0
        it += 1
        if it % stop.check_every == 0:
            ok, rms, mx = stop.converged(x)
            report(it, e, rms, mx)
            if ok and stop.settled(energies, energy.magnitude):
                reason = "converged"
                break
            if not np.isfinite(rms):
                reason = "diverged"
                break
            if time.monotonic() > stop.deadline:
                reason = "time_limit"
                break
    ok, rms, mx = stop.converged(x)
    return SolveResult(x, it, "converged" if ok and (reason == "converged" or not stop.settle) else reason, rms, mx)


def gradient_descent(energy, x0, free, stop, *, floor_z=None, report: Report = _noreport, step: float | None = None) -> SolveResult:
    """The paper's fixed-step gradient descent; ``step`` defaults to 1 / (Lipschitz bound)."""
    return _fixed_step(energy, x0, free, stop, floor_z, report, step, 0.0)


def dynamics(
    energy, x0, free, stop, *, floor_z=None, report: Report = _noreport, step: float | None = None, damping: float = 0.1
) -> SolveResult:
    """Damped second-order dynamics: velocity keeps ``1 - damping`` of itself each step."""
    return _fixed_step(energy, x0, free, stop, floor_z, report, step, 1.0 - float(damping))


SOLVERS: dict[str, Callable[..., SolveResult]] = {
    "lbfgs": lbfgs,
    "lbfgs_scipy": lbfgs_scipy,
    "gradient_descent": gradient_descent,
    "dynamics": dynamics,
}
