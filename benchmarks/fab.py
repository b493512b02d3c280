"""Benchmark the fabrication stages' heavy calls as the surface grows.

    python benchmarks/fab.py                     # surfaces of about 50k / 200k / 800k faces
    python benchmarks/fab.py --quick             # about 5k / 20k faces, a smoke check
    python benchmarks/fab.py --sizes 50000,200000 --repeat 5

One real surface is made once: the recipe ``recipes/pseudosphere.yaml`` built
up to ``embed`` (in a temporary cache, or ``--cache DIR`` to keep it between
runs) at an edge length that gives about a quarter of the smallest size
(the recipe itself uses 6 000 faces; finer embeddings of it are rougher at
the edge scale, and the 50 000-face one does not thicken at 1.6 mm).
Each size is that embedding refined by subdivision, every triangle split in
four, so only the face count grows and the cost growth is a clean
n-scaling. By default (``--refine auto``) the check stage's calls get
midpoint subdivision, new vertices at the edges' midpoints: the
piecewise-flat surface stays exactly the same. Thicken and simplify get
Loop subdivision, vertices moved by Loop's weights: a smooth surface close
to the embedding, its curvature spread over the fine faces. Midpoint
refinement keeps all the curvature in the coarse mesh's creases and
corners, and once the faces are much smaller than the wall those fold the
offset sheets on both sides, so the thicken stage rightly refuses the
800k-face one. (Midpoint refinement also makes many coplanar neighbours,
which take the intersection test's slower coplanar path.) The print is
always refined by midpoints: its plate's edges and struts stay sharp.

Per size it times, as the stages call them:

* ``intersect``: :func:`fabkit.meshops.intersect.intersecting_pairs` on the
  surface at print scale (the check stage);
* ``clearance``: :func:`fabkit.fab.check.clearance.clearance` up to 5 mm (the check stage);
* ``thicken``: :func:`fabkit.fab.thicken.stage.thicken_surface`, 1.6 mm wall,
  90 mm print (the thicken stage; it runs the intersection test on the shell);
* ``simplify``: :func:`fabkit.fab.simplify.simplify_solid` of that solid to a
  quarter of its faces (the simplify stage; it re-tests the result);
* ``intersect (print)``: ``intersecting_pairs`` on the support stage's print
  (surface, plate and struts: long thin plate triangles and small strut
  faces together), made once from the base embedding (thicken, simplify,
  support as the recipe says; the support stage's defaults if the recipe's
  supports fail at this resolution) and refined by midpoints, one
  subdivision per further size (the validate stage's intersection check).

Prints one table per call: faces, median seconds over ``--repeat`` runs (3
below 500k faces, 1 above, unless given), the growth exponent
log(t2/t1) / log(n2/n1) from the previous size and, beside it, the exponent
n log n itself would show; a number well above that one grows faster than
n log n. Times are wall seconds on a machine that others share: the load
average is printed before each table.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import growth, load, machine, median_time, nlogn_growth, revision  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RECIPE = ROOT / "recipes" / "pseudosphere.yaml"
SIZE_MM, THICKNESS_MM, SEARCH_MM = 90.0, 1.6, 5.0


def subdivide(V: np.ndarray, F: np.ndarray, labels: np.ndarray):
    """Midpoint subdivision: every face into four, sharing the new edge midpoints.

    Parameters
    ----------
    V : (n, 3) float64
    F : (m, 3) int64, oriented
    labels : (m,) int32

    Returns
    -------
    V2 : (n + e, 3) float64
        The old vertices, then one midpoint per edge.
    F2 : (4 m, 3) int64
        Same orientation as the parents.
    labels2 : (4 m,) int32
        Each child keeps its parent's label.
    """
    n = np.int64(len(V))
    E = np.stack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=1).reshape(-1, 2)
    E = np.sort(E, axis=1)
    key = E[:, 0] * n + E[:, 1]
    uniq, inv = np.unique(key, return_inverse=True)
    i, j = uniq // n, uniq % n
    V2 = np.concatenate([V, 0.5 * (V[i] + V[j])])
    ab, bc, ca = (n + inv.reshape(-1, 3)).T
    a, b, c = F.T
    F2 = np.concatenate([np.c_[a, ab, ca], np.c_[ab, b, bc], np.c_[ca, bc, c], np.c_[ab, bc, ca]])
    return V2, F2, np.tile(np.asarray(labels, np.int32), 4)


def loop_subdivide(V: np.ndarray, F: np.ndarray, labels: np.ndarray):
    """Loop subdivision: the faces of :func:`subdivide`, with Loop's smoothing weights.

    Interior edge points are 3/8 of the edge's ends plus 1/8 of the two
    opposite vertices; vertices move to (1 - k beta) of themselves plus beta
    of each of their k neighbours (Loop's beta); on the boundary, edge points
    are midpoints and vertices 3/4 of themselves plus 1/8 of each boundary
    neighbour. The limit is a smooth surface close to the coarse one (within
    about the edge length squared times its curvature), with the curvature
    spread over the fine faces instead of kept in the coarse mesh's creases.

    Same parameters and returns as :func:`subdivide`.
    """
    n = np.int64(len(V))
    slots = np.stack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=1).reshape(-1, 2)
    opposite = F[:, [2, 0, 1]].reshape(-1)
    E = np.sort(slots, axis=1)
    uniq, inv, faces_at = np.unique(E[:, 0] * n + E[:, 1], return_inverse=True, return_counts=True)
    i, j = uniq // n, uniq % n
    opp = np.stack([np.bincount(inv, weights=V[opposite, k], minlength=len(uniq)) for k in range(3)], axis=1)
    interior = faces_at == 2
    edge_pts = np.where(interior[:, None], 0.375 * (V[i] + V[j]) + 0.125 * opp, 0.5 * (V[i] + V[j]))
    valence = np.bincount(np.r_[i, j], minlength=len(V)).astype(np.float64)
    around = np.stack([np.bincount(np.r_[i, j], weights=np.r_[V[j, k], V[i, k]], minlength=len(V)) for k in range(3)], axis=1)
    b = ~interior
    on_rim = np.bincount(np.r_[i[b], j[b]], minlength=len(V))
    rim_sum = np.stack([np.bincount(np.r_[i[b], j[b]], weights=np.r_[V[j[b], k], V[i[b], k]], minlength=len(V)) for k in range(3)], axis=1)
    k = np.maximum(valence, 1.0)
    beta = (0.625 - (0.375 + 0.25 * np.cos(2 * np.pi / k)) ** 2) / k
    moved = (1.0 - k * beta)[:, None] * V + beta[:, None] * around
    moved = np.where((on_rim == 2)[:, None], 0.75 * V + 0.125 * rim_sum, moved)
    moved = np.where(((on_rim > 0) & (on_rim != 2))[:, None], V, moved)  # a corner of the rim stays
    V2 = np.concatenate([moved, edge_pts])
    ab, bc, ca = (n + inv.reshape(-1, 3)).T
    a, b_, c = F.T
    F2 = np.concatenate([np.c_[a, ab, ca], np.c_[ab, b_, bc], np.c_[ca, bc, c], np.c_[ab, bc, ca]])
    return V2, F2, np.tile(np.asarray(labels, np.int32), 4)


REFINE = {"loop": loop_subdivide, "midpoint": subdivide}


def refine_to(V, F, labels, target: int, step=subdivide):
    """Subdivide with ``step`` until the face count is nearest ``target`` (on a log scale)."""
    while len(F) * 2 < target:  # 4 m is nearer than m once m < target / 2
        V, F, labels = step(V, F, labels)
    return V, F, labels


def base_surface(smallest: int, cache: Path):
    """The pseudosphere recipe embedded at about ``smallest / 4`` faces (at least 1 500).

    Returns (surface IntrinsicMesh, positions (n, 3) float64 hyperbolic units, edge length, seconds).
    """
    from fabkit.mesh import Embedding, IntrinsicMesh
    from fabkit.recipe import load_recipe
    from fabkit.pipeline.cache import Cache
    from fabkit.pipeline.runner import build
    from fabkit.surfaces import estimate_faces

    want = max(1500, smallest // 4)
    base = load_recipe(RECIPE).surface
    edge = float(base.edge_length) * float(np.sqrt(estimate_faces(base) / want))
    edge = float(f"{edge:.4g}")
    t0 = time.perf_counter()
    res = build(RECIPE, overrides=[f"surface.edge_length={edge}"], until="embed", cache_dir=cache)
    if res.exit_code != 0:
        raise SystemExit(f"building the base embedding failed: {res.error}")
    seconds = time.perf_counter() - t0
    plans = {p.name: p for p in res.stages}
    store = Cache(cache)
    surface = IntrinsicMesh.from_artifact(store.load("surface", plans["surface"].key))
    emb = Embedding.from_artifact(store.load("embed", plans["embed"].key))
    return surface, emb.positions, edge, seconds


def make_print(surface, positions):
    """The support stage's print of the base embedding (the recipe's thicken, simplify and support sections).

    Returns (V (n, 3) float64 mm, F (m, 3) int64, labels (m,) int32, info).
    """
    from fabkit.fab.simplify import simplify_solid
    from fabkit.fab.thicken.stage import thicken_surface
    from fabkit.mesh import Embedding, Solid
    from fabkit.progress import NullProgress
    from fabkit.recipe import load_recipe
    from fabkit.stages import support

    recipe = load_recipe(RECIPE)
    th = recipe.thicken
    solid = thicken_surface(
        surface, Embedding(positions, np.zeros(0)), thickness_mm=th.thickness_mm, size_mm=th.size_mm, scale_mm=th.scale_mm, rim=th.rim
    )
    solid = simplify_solid(solid, max_faces=recipe.simplify.max_faces, tolerance_mm=recipe.simplify.tolerance_mm)
    from fabkit.errors import StageFailed

    params = support.params(recipe)
    try:
        art = support.run(params, {"simplify": solid.to_artifact()}, NullProgress())
        used = "the recipe's support section"
    except StageFailed as exc:
        # The recipe's supports may suit only its own resolution: fall back to the stage's defaults.
        params = support.Section().model_dump(mode="json")
        art = support.run(params, {"simplify": solid.to_artifact()}, NullProgress())
        used = f"support defaults (the recipe's failed here: {str(exc).splitlines()[0][:80]})"
    p = Solid.from_artifact(art)
    info = dict(p.info, support_settings=used)
    return np.asarray(p.vertices, np.float64), np.asarray(p.faces, np.int64), np.asarray(p.face_labels, np.int32), info


def print_table(title: str, rows: list[tuple]) -> None:
    """rows: (faces, input faces, median s, all times, result text); a failed run has result 'failed: ...'."""
    print()
    print(f"## {title}")
    head = f"{'faces':>9s} {'input':>9s} {'median s':>9s} {'runs':>5s} {'exponent':>9s} {'n log n':>8s}  result"
    print(head)
    print("-" * len(head))
    prev = None
    for n, n_in, t, times, result in rows:
        if prev is None:
            p = q = "-"
        else:
            p = f"{growth(prev[0], prev[1], n, t):.2f}"
            q = f"{nlogn_growth(prev[0], n):.2f}"
        print(f"{n:9d} {n_in:9d} {t:9.3f} {len(times):5d} {p:>9s} {q:>8s}  {result}")
        prev = (n, t)
    sys.stdout.flush()


def attempt(fn, repeat: int):
    """Like median_time, but a StageFailed becomes the result (seconds until it failed, once)."""
    from fabkit.errors import StageFailed

    try:
        return median_time(fn, repeat) + (None,)
    except StageFailed as exc:
        return float("nan"), [], None, str(exc).splitlines()[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="sizes 5k and 20k: a smoke check")
    ap.add_argument("--sizes", default=None, help="comma-separated face counts (default 50000,200000,800000)")
    ap.add_argument("--repeat", type=int, default=None, help="runs per size (default 3 below 500k faces, 1 above)")
    ap.add_argument("--only", default="intersect,clearance,thicken,simplify,print", help="which tables, comma-separated")
    ap.add_argument(
        "--refine",
        choices=["auto"] + sorted(REFINE),
        default="auto",
        help="how the surface is refined: auto (midpoint for intersect and clearance, loop for thicken and simplify), "
        "or loop / midpoint for all",
    )
    ap.add_argument("--cache", default=None, help="keep the base embedding in this cache folder (default: a temporary one)")
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")] if args.sizes else ([5000, 20000] if args.quick else [50000, 200000, 800000])
    only = set(args.only.split(","))

    from fabkit.fab.check.clearance import clearance
    from fabkit.meshops.intersect import intersecting_pairs
    from fabkit.meshops.scale import scale_mm
    from fabkit.fab.simplify import simplify_solid
    from fabkit.fab.thicken.stage import thicken_surface
    from fabkit.mesh import Embedding

    def reps(n: int) -> int:
        return args.repeat if args.repeat is not None else (3 if n < 500_000 else 1)

    print(f"machine: {machine()}")
    print(f"fabkit: {revision()}")
    with tempfile.TemporaryDirectory(prefix="fabkit-bench-") as tmp:
        cache = Path(args.cache) if args.cache else Path(tmp) / "cache"
        surface, X, edge, secs = base_surface(min(sizes), cache)
    print(
        f"base: {RECIPE.relative_to(ROOT)} at surface.edge_length={edge}: {surface.n_vertices} vertices, "
        f"{len(surface.faces)} faces (surface + embed {secs:.1f} s{', cached' if secs < 1 else ''})"
    )
    s = scale_mm(X, size_mm=SIZE_MM)
    check_refine = "midpoint" if args.refine == "auto" else args.refine
    solid_refine = "loop" if args.refine == "auto" else args.refine
    meshes = [refine_to(X, surface.faces, surface.face_labels, n, REFINE[check_refine]) for n in sizes]
    print(f"refinement: {check_refine} subdivision for intersect and clearance, {solid_refine} for thicken and simplify")

    if "intersect" in only:
        rows = []
        for V, F, _ in meshes:
            P, n = V * s, len(F)
            t, ts, (pairs, _) = median_time(lambda: intersecting_pairs(P, F, return_points=True), reps(n))
            rows.append((n, n, t, ts, f"{len(pairs)} crossing pairs; load {load():.1f}"))
        print_table("intersect: intersecting_pairs on the surface in mm (check stage)", rows)

    if "clearance" in only:
        rows = []
        for V, F, _ in meshes:
            P, n = V * s, len(F)
            t, ts, c = median_time(lambda: clearance(P, F, SEARCH_MM, geodesic_edges=8, search=SEARCH_MM), reps(n))
            mind = "none within 5 mm" if c.min_distance is None else f"{c.min_distance:.2f} mm"
            capped = " (capped: the rest untested)" if c.sources_capped else ""
            rows.append((n, n, t, ts, f"{mind}, {c.sources_tested} sources{capped}; load {load():.1f}"))
        print_table(f"clearance: clearance up to {SEARCH_MM:g} mm (check stage)", rows)

    solids = {}
    if "thicken" in only or "simplify" in only:
        if solid_refine != check_refine:
            meshes = [refine_to(X, surface.faces, surface.face_labels, n, REFINE[solid_refine]) for n in sizes]
        rows = []
        for V, F, L in meshes:
            n = len(F)
            surf = SimpleNamespace(faces=F, face_labels=L, label_names=surface.label_names)
            emb = Embedding(V, np.zeros(0))
            t0 = time.perf_counter()
            t, ts, solid, failed = attempt(lambda: thicken_surface(surf, emb, thickness_mm=THICKNESS_MM, size_mm=SIZE_MM), reps(n))
            if failed:
                rows.append((n, n, time.perf_counter() - t0, [0.0], f"failed: {failed[:90]}; load {load():.1f}"))
                continue
            solids[n] = solid
            rows.append((n, n, t, ts, f"solid {len(solid.faces)} faces, {solid.info['rounds']} rounds; load {load():.1f}"))
        if "thicken" in only:
            print_table(f"thicken: thicken_surface, {THICKNESS_MM:g} mm wall, {SIZE_MM:g} mm print (thicken stage)", rows)

    if "simplify" in only:
        rows = []
        for n, solid in list(solids.items()):
            target = len(solid.faces) // 4
            t, ts, out, failed = attempt(lambda: simplify_solid(solid, max_faces=target), reps(n))
            result = f"failed: {failed[:90]}" if failed else f"to {len(out.faces)} faces ({out.info['method']})"
            rows.append((n, len(solid.faces), t, ts, f"{result}; load {load():.1f}"))
            del solids[n]
        print_table("simplify: simplify_solid to a quarter of the solid's faces (simplify stage; 'input' = solid faces)", rows)

    if "print" in only:
        t0 = time.perf_counter()
        PV, PF, PL, info = make_print(surface, X)
        made = time.perf_counter() - t0
        rows = []
        V, F, L = PV, PF, PL
        for k in range(len(sizes)):
            if k:
                V, F, L = subdivide(V, F, L)
            n = len(F)
            t, ts, (pairs, _) = median_time(lambda: intersecting_pairs(V, F, return_points=True), reps(n))
            rows.append((n, n, t, ts, f"{len(pairs)} crossing pairs; load {load():.1f}"))
        print_table("intersect (print): intersecting_pairs on the supported print, refined (validate stage)", rows)
        print(
            f"(print: made once from the {len(surface.faces)}-face base in {made:.1f} s: {len(PF)} faces, "
            f"{info.get('supports', 0)} struts, base {info.get('base', {}).get('kind', '?')}, {info['support_settings']}; "
            "each further row is one more subdivision)"
        )
    print(f"load average at end: {load():.1f}")


if __name__ == "__main__":
    main()
