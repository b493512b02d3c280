"""Benchmark the embed stage against plain peers on one intrinsic mesh.

    python benchmarks/embed.py            # the radius-4 disk at edge 0.1 (about 17 000 vertices)
    python benchmarks/embed.py --quick    # a radius-2.5 disk

Times, on the same mesh:

* fabkit's default embedding (growth schedule, L-BFGS, bending springs,
  hinge, repulsion);
* scipy's L-BFGS-B on the edge springs from the scaled Poincaré start
  2 P + noise, twice: each spring weighted by 1 / l^2 (its relative error
  squared, the energy fabkit's springs use) and plain (``k = 1``: the
  absolute error squared);
* the paper's fixed-step gradient descent on springs with bending springs
  (weight 0.01) from the same start;

each to rms 1e-3 (with max 2e-2) and to the *good* criterion (rms <= 1e-3,
max <= 2e-2, p99 dihedral <= 30 deg, no self-intersecting faces). Peers are
capped at ``--cap`` times fabkit's time (10 by default) and reported as not
reached when capped. Prints one table.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from fabkit.embedding.driver import EmbedOptions, embed
from fabkit.embedding.energy import Energy, Springs
from fabkit.embedding.quality import dihedral_deg, relative_residual, rms_max
from fabkit.meshops.intersect import intersecting_faces
from fabkit.embedding.solvers import lipschitz_estimate
from fabkit.embedding.start import poincare
from fabkit.mesh import BEND, EDGE
from fabkit.surfaces import disk, generate

RMS, MAX, P99 = 1e-3, 2e-2, 30.0


def machine() -> str:
    model = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return f"{os.cpu_count()} cores (nproc), {model}, Python {platform.python_version()}, load average {load:.1f} at start"


class Watch:
    """Records when a run first reaches rms 1e-3 and when it first is good."""

    def __init__(self, mesh, t0: float):
        self.mesh = mesh
        self.t0 = t0
        self.edges = mesh.springs[mesh.spring_kind == EDGE]
        self.rest = mesh.rest[mesh.spring_kind == EDGE]
        self.t_rms = self.t_good = None
        self.it_rms = self.it_good = None
        self.last_good_check = -np.inf
        self.row: dict = {}

    def figures(self, x: np.ndarray, with_intersections: bool) -> dict:
        rms, mx = rms_max(relative_residual(x, self.edges, self.rest))
        p99 = float(np.percentile(dihedral_deg(x, self.mesh.faces), 99))
        out = {"rms": rms, "max": mx, "p99": p99}
        if with_intersections:
            out["crossing"] = len(intersecting_faces(x, self.mesh.faces))
        return out

    def check(self, x: np.ndarray, it: int) -> bool:
        """True once good; every call is cheap unless the residual and dihedral pass."""
        now = time.monotonic() - self.t0
        rms, mx = rms_max(relative_residual(x, self.edges, self.rest))
        if self.t_rms is None and rms <= RMS and mx <= MAX:
            self.t_rms, self.it_rms = now, it
        if rms <= RMS and mx <= MAX and now - self.last_good_check > 2.0:
            self.last_good_check = now
            p99 = float(np.percentile(dihedral_deg(x, self.mesh.faces), 99))
            if p99 <= P99 and len(intersecting_faces(x, self.mesh.faces)) == 0:
                self.t_good, self.it_good = now, it
                return True
        return False


def run_lbfgsb(mesh, cap_s: float, seed: int, relative: bool = True):
    from scipy.optimize import minimize

    x0 = poincare(mesh, np.random.default_rng(seed))
    e = mesh.spring_kind == EDGE
    k = 1.0 / mesh.rest[e] ** 2 if relative else np.ones(int(e.sum()))
    energy = Energy([Springs(mesh.springs[e, 0], mesh.springs[e, 1], mesh.rest[e], k)])
    t0 = time.monotonic()
    watch = Watch(mesh, t0)
    state = {"it": 0}

    def fun(v):
        en, g = energy.value_grad(v.reshape(-1, 3))
        return en, g.ravel()

    def callback(intermediate_result):
        state["it"] += 1
        if state["it"] % 10 == 0:
            if watch.check(intermediate_result.x.reshape(-1, 3), state["it"]) or time.monotonic() - t0 > cap_s:
                raise StopIteration

    res = minimize(fun, x0.ravel(), jac=True, method="L-BFGS-B", callback=callback, options={"maxiter": 10**7, "ftol": 0.0, "gtol": 0.0, "maxcor": 10})
    x = res.x.reshape(-1, 3)
    return watch, x, state["it"], time.monotonic() - t0


def run_gradient_descent(mesh, cap_s: float, seed: int, bending: float = 0.01):
    x = poincare(mesh, np.random.default_rng(seed))
    k = np.where(mesh.spring_kind == BEND, bending, 1.0) / mesh.rest**2
    energy = Energy([Springs(mesh.springs[:, 0], mesh.springs[:, 1], mesh.rest, k)])
    eta = 1.0 / lipschitz_estimate(energy, len(x))
    t0 = time.monotonic()
    watch = Watch(mesh, t0)
    it = 0
    while time.monotonic() - t0 < cap_s:
        _, g = energy.value_grad(x)
        x -= eta * g
        it += 1
        if it % 50 == 0 and watch.check(x, it):
            break
    return watch, x, it, time.monotonic() - t0


def fmt_t(t):
    return "not reached" if t is None else f"{t:.1f} s"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="radius-2.5 disk instead of radius 4")
    ap.add_argument("--radius", type=float, default=None, help="disk radius, hyperbolic units")
    ap.add_argument("--edge", type=float, default=0.1, help="edge length, hyperbolic units")
    ap.add_argument("--cap", type=float, default=10.0, help="peers stop after this many times fabkit's time")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    radius = args.radius if args.radius is not None else (2.5 if args.quick else 4.0)
    mesh = generate(disk.Section(radius=radius, edge_length=args.edge))
    print(f"machine: {machine()}")
    print(f"mesh: disk radius {radius:g}, edge {args.edge:g}: {mesh.n_vertices} vertices, {len(mesh.faces)} faces, {len(mesh.springs)} springs")

    t0 = time.monotonic()
    emb = embed(mesh, EmbedOptions(seed=args.seed))
    t_fab = time.monotonic() - t0
    watch = Watch(mesh, t0)
    fab = watch.figures(emb.positions, True)
    good = fab["rms"] <= RMS and fab["max"] <= MAX and fab["p99"] <= P99 and fab["crossing"] == 0
    rows = [("fabkit default", t_fab if fab["rms"] <= RMS and fab["max"] <= MAX else None, t_fab if good else None, emb.info["iterations"], fab, t_fab)]

    cap = args.cap * t_fab
    peers = (
        ("scipy L-BFGS-B, springs", run_lbfgsb),
        ("L-BFGS-B, plain springs", lambda mesh, cap, seed: run_lbfgsb(mesh, cap, seed, relative=False)),
        ("gradient descent (paper)", run_gradient_descent),
    )
    for name, fn in peers:
        w, x, it, spent = fn(mesh, cap, args.seed)
        rows.append((name, w.t_rms, w.t_good, it, w.figures(x, True), spent))

    head = f"{'method':26s} {'to rms 1e-3':>12s} {'to good':>12s} {'iters':>7s} {'rms':>9s} {'max':>9s} {'p99 deg':>8s} {'crossing':>9s} {'ran':>8s} {'rms x':>7s} {'good x':>7s}"
    print(head)
    print("-" * len(head))
    for name, t_rms, t_good, it, f, spent in rows:
        rx = "-" if t_rms is None or rows[0][1] is None else f"{t_rms / rows[0][1]:.2f}"
        gx = "-" if t_good is None or rows[0][2] is None else f"{t_good / rows[0][2]:.2f}"
        print(
            f"{name:26s} {fmt_t(t_rms):>12s} {fmt_t(t_good):>12s} {it:7d} {f['rms']:9.2e} {f['max']:9.2e} {f['p99']:8.1f} {f['crossing']:9d} {spent:7.1f}s {rx:>7s} {gx:>7s}"
        )
    print(f"(peers capped at {args.cap:g} x fabkit's {t_fab:.1f} s; 'rms x' / 'good x': peer time over fabkit's; fabkit stop: {emb.info['stop_reason']})")


if __name__ == "__main__":
    main()
