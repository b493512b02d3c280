"""Embed an intrinsic mesh: assemble the energy, pick the start and schedule, solve, measure.

:func:`embed` is what the embed stage calls; :class:`EmbedOptions` holds the
stage's effective parameters (hyperbolic units unless a name says ``_mm``).
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from fabkit.embedding import intrinsic, quality
from fabkit.embedding.energy import Energy, Floor, Gravity, Hinge, Rising, Springs, Steepness, face_areas, vertex_areas
from fabkit.embedding.repulsion import BarrierRepulsion, CoulombRepulsion, CutoffRepulsion, pairs_within
from fabkit.embedding.schedule import Growth, grow
from fabkit.embedding.solvers import SOLVERS, SolveResult, Stop
from fabkit.embedding.start import STARTS, centre_uv
from fabkit.mesh import BEND, EDGE, SHEAR, Embedding, IntrinsicMesh

#: Solver names of the embed section and the minimiser each uses.
SOLVER_OF = {"default": "lbfgs", "lbfgs": "lbfgs", "gradient_descent": "gradient_descent", "dynamics": "dynamics"}

#: Far pairs, for every repulsion and the reported clearance: at least this many gaps apart on the
#: surface. (A crease the surface is folded along, such as the printable walls' start, keeps its two
#: leaves closer than that near its fold.)
EXCLUSION_GAPS = 3.0

#: Relaxations of the whole surface after the last, while pairs still start one below their floor.
BARRIER_ROUNDS = 6

#: ``fold: auto``'s floor, as a fraction of the distance on the surface: the check stage's rule for far apart.
FOLD_AUTO = 0.5

#: Pin selections by name (see :func:`select_pins`).
PIN_SELECTIONS = ("boundary", "boundary_inner", "boundary_outer", "centre")


@dataclass
class EmbedOptions:
    """Effective parameters of an embedding.

    Attributes
    ----------
    solver : str
        A key of :data:`SOLVER_OF`.
    bending, shear : float
        Stiffness of BEND and SHEAR springs relative to EDGE springs.
    hinge : float
        Weight of the dihedral bending energy ``sum (1 - cos theta)`` over
        interior edges (0 turns it off).
    seed : int
        Seed of the numpy Generator for the start's noise.
    rms, max : float
        Stop tolerances on the relative residual of EDGE springs.
    max_iterations : int
        Budget of solver iterations, summed over the schedule.
    time_limit_s : float
    repulsion : float
        Weight of the repulsion (0 turns it off).
    repulsion_kind : str
        ``barrier`` (far pairs never come closer than the gap: see
        :class:`fabkit.embedding.repulsion.BarrierRepulsion`; needs L-BFGS's line search),
        ``cutoff`` (a soft penalty, KD-tree, O(n log n)), ``coulomb`` (all pairs,
        O(n^2)), or ``auto``: barrier with L-BFGS, cutoff with the fixed-step solvers.
    fold : float or "auto"
        With the barrier, also hold vertex pairs from two edge lengths apart on
        the surface up to the far pairs' exclusion at least ``fold`` times that
        distance apart in space (0: off): a tight fold of the sheet cannot then
        pass through itself. See :class:`fabkit.embedding.repulsion.BarrierRepulsion`.
        ``auto``: off until a relaxation (a ring of the growth) ends with such a
        pair closer than :data:`FOLD_AUTO` times its distance on the surface,
        then :data:`FOLD_AUTO` for every relaxation after it (see :func:`_tight_fold`).
    gap : float or None, hyperbolic units
        Distance to keep between parts far apart on the surface (from the
        print's gap in mm and scale); None: one median edge length.
    scale_mm, size_mm : float or None
        Print scale (mm per hyperbolic unit) or largest print extent (mm),
        for reporting the clearance in mm.
    gravity : float
        ``m g`` per unit of intrinsic area (energy per unit height).
    pins : list of str or int
        Pinned vertices: names from :data:`PIN_SELECTIONS` or vertex indices.
    floor : float or None, hyperbolic units
        z of a floor plane the surface may not cross.
    start : str
        ``auto`` or a key of :data:`fabkit.embedding.start.STARTS`.
    schedule : str
        ``auto``, ``grow`` or ``none``.
    ring_width, window : float, hyperbolic units
        Growth schedule: width of each added ring, width of the band relaxed after it.
    ring_iterations : int
        Iterations allowed per ring.
    ring_tolerance : float
        Rings are relaxed to this fraction of the tolerances, so that the
        whole surface meets them without a long final polish.
    settle : str
        ``auto`` (on when gravity or a floor acts), ``on`` or ``off``: once
        the residual is within tolerance, the last relaxation of the whole
        surface goes on until the energy stops falling (see
        :meth:`fabkit.embedding.solvers.Stop.settled`).
    settle_rtol : float
        Settled when the energy fell by less than this fraction in
        ``settle_window`` iterations.
    settle_window : int
    steep : float
        Weight of the printable-walls term (:class:`fabkit.embedding.energy.Steepness`;
        0 turns it off): faces above the floor are pushed to within
        ``steep_deg`` of vertical.
    steep_deg : float
        The overhang limit the walls keep to, degrees from vertical.
    steep_band : float or None, hyperbolic units
        Faces this close to the floor (centroid height) are left alone: the
        crease's trough rests on the base there instead of folding tighter than
        the wall allows. None: two edge lengths.
    """

    solver: str = "default"
    bending: float = 0.01
    shear: float = 1.0
    hinge: float = 1e-3
    seed: int = 0
    rms: float = 1e-3
    max: float = 2e-2
    max_iterations: int = 100_000
    time_limit_s: float = 600.0
    repulsion: float = 1.0
    repulsion_kind: str = "auto"
    fold: float | str = 0.0
    gap: float | None = None
    scale_mm: float | None = None
    size_mm: float | None = None
    gap_mm: float | None = None
    gravity: float = 0.0
    pins: list = field(default_factory=list)
    floor: float | None = None
    start: str = "auto"
    schedule: str = "auto"
    ring_width: float = 0.1
    window: float = 0.6
    ring_iterations: int = 2000
    ring_tolerance: float = 0.8
    settle: str = "auto"
    settle_rtol: float = 1e-7
    settle_window: int = 100
    steep: float = 0.0
    steep_deg: float = 40.0
    steep_band: float | None = None


def select_pins(mesh: IntrinsicMesh, pins: list) -> np.ndarray:
    """Vertex indices of a pin selection.

    ``boundary``: every boundary vertex; ``boundary_inner`` / ``boundary_outer``:
    the boundary loop of least / greatest intrinsic length; ``centre``: the
    vertex farthest from the boundary; an int: that vertex.

    Returns
    -------
    (p,) int64, sorted, unique.
    """
    out: list[np.ndarray] = []
    loops = intrinsic.boundary_loops(mesh.faces) if any(isinstance(p, str) for p in pins) else []

    def loop_length(loop: np.ndarray) -> float:
        if is_picture(mesh):
            return float(spring_length(mesh, loop, np.roll(loop, -1)).sum())
        a, b = mesh.uv[loop], mesh.uv[np.roll(loop, -1)]
        return float(intrinsic.distance(a, b, mesh.model, mesh.period).sum())

    for p in pins:
        if isinstance(p, (int, np.integer)) and not isinstance(p, bool):
            if not 0 <= int(p) < mesh.n_vertices:
                raise ValueError(f"pin vertex {p} is out of range: the mesh has {mesh.n_vertices} vertices")
            out.append(np.array([int(p)]))
        elif p == "boundary":
            out.extend(loops)
        elif p in ("boundary_inner", "boundary_outer"):
            if not loops:
                raise ValueError(f"pin {p!r}: the mesh has no boundary")
            lengths = [loop_length(lp) for lp in loops]
            out.append(loops[int(np.argmin(lengths) if p == "boundary_inner" else np.argmax(lengths))])
        elif p == "centre":
            if len(loops) >= 2:
                raise ValueError(f"pin 'centre': the surface has {len(loops)} boundaries and no centre; pin boundary_inner or a vertex")
            c = centre_uv(mesh)
            out.append(np.array([int(np.argmin(np.linalg.norm(mesh.uv - c, axis=1)))]))
        else:
            raise ValueError(f"unknown pin selection {p!r}; expected a vertex index or one of {', '.join(PIN_SELECTIONS)}")
    if not out:
        return np.zeros(0, dtype=np.int64)
    return np.unique(np.concatenate(out)).astype(np.int64)


def is_picture(mesh: IntrinsicMesh) -> bool:
    """Whether ``mesh.uv`` only draws the surface: a user's mesh whose lengths come from the file
    (``surface.lengths: file``). The model's distances and polar coordinates are then not the
    surface's, and the mesh's own springs measure it."""
    return mesh.info.get("lengths") == "file"


def spring_length(mesh: IntrinsicMesh, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(k,) intrinsic lengths of the edges (a, b), k pairs of vertices joined by an EDGE spring (NaN for any other pair)."""
    e = mesh.spring_kind == EDGE
    return intrinsic.PairTable(mesh.n_vertices, mesh.springs[e, 0], mesh.springs[e, 1], mesh.rest[e])(a, b, missing=np.nan)


def surface_distance(mesh: IntrinsicMesh, reach: float) -> intrinsic.SurfaceDistance:
    """Shortest paths along the edge and bending springs, for pairs up to ``reach`` apart (see :func:`is_picture`)."""
    sel = (mesh.spring_kind == EDGE) | (mesh.spring_kind == BEND)
    return intrinsic.SurfaceDistance(mesh.n_vertices, mesh.springs[sel], mesh.rest[sel], reach)


def _polar(mesh: IntrinsicMesh, c: np.ndarray, source: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Geodesic polar coordinates ``(r, theta)`` about the model point ``c``.

    For a picture (:func:`is_picture`) ``theta`` is the picture's angle and
    ``r`` the distance along the edges from ``source``; from a boundary loop
    it starts at the radius of a circle as long as the loop.
    """
    r, theta = intrinsic.log_map(mesh.uv, c, mesh.model)
    if not is_picture(mesh):
        return r, theta
    e = mesh.spring_kind == EDGE
    d = intrinsic.graph_distance(mesh.n_vertices, mesh.springs[e], mesh.rest[e], source)
    loops = intrinsic.boundary_loops(mesh.faces) if len(source) > 1 else []
    ring = next((lp for lp in loops if np.isin(lp, source).all()), None)
    if ring is not None:
        radius = float(spring_length(mesh, ring, np.roll(ring, -1)).sum()) / (2 * np.pi)
        arc_k: dict[float, Callable[[float], float]] = {-1.0: np.arcsinh, 0.0: float, 1.0: lambda t: float(np.arcsin(min(t, 1.0)))}
        d = d + arc_k[intrinsic.curvature_of(mesh.model)](radius)
    return np.where(np.isfinite(d), d, 0.0), theta


def _growth_source(mesh: IntrinsicMesh, pinned: np.ndarray) -> np.ndarray:
    if len(pinned):
        return pinned
    loops = intrinsic.boundary_loops(mesh.faces)
    if len(loops) >= 2:
        return select_pins(mesh, ["boundary_inner"])
    return select_pins(mesh, ["centre"])


def _core_positions(mesh: IntrinsicMesh, source: np.ndarray, rng) -> np.ndarray:
    """Flat start about the source: geodesic polar coordinates, radius stretched to the source's circumference."""
    curv = intrinsic.curvature_of(mesh.model)
    if len(source) == 1:
        c = mesh.uv[source[0]]
    else:
        amb = intrinsic.ambient(mesh.uv[source], mesh.model).mean(axis=0)
        if curv < 0:
            amb = amb / np.sqrt(amb[2] ** 2 - amb[0] ** 2 - amb[1] ** 2)
            w = amb[:2] / (1 + amb[2])
            c = w if mesh.model == "poincare_disk" else _disk_to_uhp(w)
        elif curv > 0:
            amb = amb / np.linalg.norm(amb)
            c = amb[:2] / (1 + amb[2])
        else:
            c = amb[:2]
    r, theta = _polar(mesh, c, source)
    r_src = float(np.mean(r[source]))
    sine_k: dict[float, Callable[[Any], Any]] = {-1.0: np.sinh, 0.0: lambda t: t, 1.0: np.sin}
    sk = sine_k[curv]
    rho = sk(r_src) + (r - r_src)
    # About a centre vertex of a hyperbolic surface: on the saddle z = (x^2 - y^2) / 2 (Gaussian curvature
    # -1 there), so the core need not buckle to fit its longer circles; flat, it crumples at the mesh scale.
    # About a loop (an inner boundary, pins) the loop stays a flat circle.
    px, py = rho * np.cos(theta), rho * np.sin(theta)
    saddle = 0.5 * (px**2 - py**2) if (curv < 0 and len(source) == 1) else np.zeros(len(px))
    x = np.column_stack([px, py, saddle])
    # Seeded noise, tiny: it only breaks the symmetry of exactly planar starts (curvature 0 and +1).
    h = float(np.median(mesh.rest[mesh.spring_kind == EDGE]))
    return x + rng.normal(0.0, 1e-3 * h, size=x.shape)


#: How much a printable surface must rise per unit of intrinsic distance from its crease (see :class:`Rising`).
RISE_SLOPE = 0.1


def crease_distance(mesh: IntrinsicMesh) -> np.ndarray | None:
    """(n,) intrinsic distance of every vertex from the crease of :func:`_folded` (the geodesic
    through the centre along theta = 0); None where there is no such crease (quotients, spheres)."""
    curv = intrinsic.curvature_of(mesh.model)
    if mesh.period is not None or curv > 0:
        return None
    c = centre_uv(mesh)
    r, theta = _polar(mesh, c, np.array([int(np.argmin(np.linalg.norm(mesh.uv - c, axis=1)))]))
    return np.arcsinh(np.sinh(r) * np.abs(np.sin(theta))) if curv < 0 else r * np.abs(np.sin(theta))


def _rising(d: np.ndarray | None, edges: np.ndarray, rest: np.ndarray, weight: float) -> Rising | None:
    """The :class:`Rising` term away from the crease, ``d`` the distance from it (:func:`crease_distance`)."""
    if d is None:
        return None
    a, b = edges[:, 0], edges[:, 1]
    far = d[b] >= d[a]
    i, j = np.where(far, a, b), np.where(far, b, a)
    return Rising(i, j, RISE_SLOPE * np.abs(d[b] - d[a]), np.full(len(i), weight) * (np.median(rest) / rest) ** 2)


def _folded(x: np.ndarray, centre: np.ndarray, limit_deg: float, floor: float) -> np.ndarray:
    """The flat core folded along the line y = centre's y, both halves rising at ``limit_deg`` from vertical plus a margin.

    A fold along a straight line is isometric; its crease rests on the floor
    and both leaves stand steep enough to print, like a taco: the start of a
    surface that grows upward instead of over the bed.
    """
    tilt = np.radians(max(limit_deg - 10.0, 5.0))  # from vertical
    d = x[:, 1] - centre[1]
    out = x.copy()
    out[:, 1] = centre[1] + d * np.sin(tilt)
    out[:, 2] = floor + np.abs(d) * np.cos(tilt)
    return out


def _disk_to_uhp(w: np.ndarray) -> np.ndarray:
    z = complex(w[0], w[1])
    h = 1j * (1 + z) / (1 - z)
    return np.array([h.real, h.imag])


def _report_fn(progress, t0: float, fraction: Callable[[], float | None], settling: Callable[[], bool], window: int, every_s: float = 0.2):
    """The solvers' report: iterations, energy and residual; while settling, how far the energy fell over the window.

    The settle ends when that fall is below ``settle_rtol`` of the energy's size; showing it tells a user
    watching a long settle (minutes for a hung coral) that it is still going and slowing down.
    """
    last = [0.0]
    history: deque[tuple[int, float]] = deque()

    def report(i: int, e: float, rms: float, mx: float) -> None:
        if progress is None:
            return
        if settling():
            if history and i <= history[-1][0]:
                history.clear()  # a new relaxation counts from 1 again
            history.append((i, e))
            while history[0][0] < i - window:
                history.popleft()
        now = time.monotonic()
        if now - last[0] < every_s:
            return
        last[0] = now
        tail = f"rms {rms:.2e}  max {mx:.2e}  {now - t0:.0f} s"
        text = f"iter {i}  E {e:.3g}  {tail}"
        if settling() and len(history) > 1:  # first what matters while settling (a narrow terminal cuts the line)
            text = f"settling: iter {i}  E {e:.3g}, fell {history[0][1] - e:.1e} in the last {i - history[0][0]}  {tail}"
        progress.update(text, fraction=fraction())

    return report


def embed(mesh: IntrinsicMesh, options: EmbedOptions = EmbedOptions(), progress=None, start_positions: np.ndarray | None = None) -> Embedding:
    """Find positions in R^3 whose spring lengths match the intrinsic targets.

    Parameters
    ----------
    mesh : IntrinsicMesh
    options : EmbedOptions
    progress : fabkit.progress.Progress or None
    start_positions : (n, 3) float64 or None
        Start here instead of at ``options.start`` (the schedule is then ``none``).

    Returns
    -------
    Embedding
        ``info`` carries ``residual_rms``, ``residual_max`` (EDGE springs),
        ``seconds``, ``iterations``, ``stop_reason``, ``min_clearance``
        (hyperbolic units) and ``min_clearance_mm``, ``dihedral_p99_deg``,
        ``dihedral_max_deg``, ``solver``, ``schedule``, ``start`` and the
        repulsion's ``gap``.
    """
    t0 = time.monotonic()
    if options.solver not in SOLVER_OF:
        raise ValueError(f"unknown solver {options.solver!r}; expected one of {', '.join(SOLVER_OF)}")
    n = mesh.n_vertices
    rng = np.random.default_rng(options.seed)
    kind = mesh.spring_kind
    weight = np.select([kind == EDGE, kind == BEND, kind == SHEAR], [1.0, options.bending, options.shear], 0.0)
    keep = weight > 0
    springs = Springs(mesh.springs[keep, 0], mesh.springs[keep, 1], mesh.rest[keep], weight[keep] / mesh.rest[keep] ** 2)
    is_edge = kind == EDGE
    edges, edge_rest = mesh.springs[is_edge], mesh.rest[is_edge]
    h = float(np.median(edge_rest))

    # a picture's model distances are not the surface's: its springs measure it, as far as the far pairs' exclusion
    on_mesh = surface_distance(mesh, EXCLUSION_GAPS * max(h, options.gap or h)) if is_picture(mesh) else None

    def pair_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        if on_mesh is None:
            return intrinsic.distance(mesh.uv[a], mesh.uv[b], mesh.model, mesh.period)
        on_mesh.extend(EXCLUSION_GAPS * rep["gap"])
        return on_mesh(a, b)

    rep = {"gap": max(h, options.gap) if options.gap is not None else h}
    kind = options.repulsion_kind
    if kind == "auto":
        kind = "barrier" if SOLVER_OF.get(options.solver) == "lbfgs" else "cutoff"
    if kind not in ("barrier", "cutoff", "coulomb"):
        raise ValueError(f"unknown repulsion_kind {options.repulsion_kind!r}; expected auto, barrier, cutoff or coulomb")
    if kind == "barrier" and SOLVER_OF.get(options.solver) != "lbfgs":
        raise ValueError(f"repulsion_kind barrier needs a line search: solver {options.solver!r} takes fixed steps (use cutoff)")
    state_rep: dict[str, int] = {"lowered": 0}
    # fold: auto watches the pairs it would hold and holds them once a relaxation ends with one below its floor
    if isinstance(options.fold, str) and options.fold != "auto":
        raise ValueError(f"unknown fold {options.fold!r}; expected auto or a fraction from 0 to 0.9")
    fold_auto = options.fold == "auto" and kind == "barrier" and options.repulsion > 0
    fold_min = 2.0 * h
    # "at": the relaxation whose end set an auto fold's floor (-1: none); that floor holds from the one after
    fold = {"value": 0.0 if options.fold == "auto" else float(options.fold), "at": -1, "relaxations": 0}

    def repulsion_term(x: np.ndarray, placed: np.ndarray):
        g = rep["gap"]
        active = np.nonzero(placed)[0]
        if kind == "barrier":
            term = BarrierRepulsion(
                g, EXCLUSION_GAPS * g, options.repulsion, pair_distance, x, active=active, fold=fold["value"], fold_min=fold_min
            )
            state_rep["lowered"] = term.lowered
            return term
        return {"cutoff": CutoffRepulsion, "coulomb": CoulombRepulsion}[kind](g, EXCLUSION_GAPS * g, options.repulsion, pair_distance, active=active)

    extra_terms: list = []
    if options.gravity:
        a, b, c = (mesh.faces[:, k] for k in range(3))
        sides = np.column_stack(
            [pair_distance(b, c), pair_distance(c, a), pair_distance(a, b)]
        )
        extra_terms.append(Gravity(options.gravity * vertex_areas(n, mesh.faces, sides, mesh.curvature)))
    if options.steep > 0 and options.floor is None:
        options = replace(options, floor=0.0)
    if options.floor is not None:
        extra_terms.append(Floor(float(options.floor), weight=1.0 / h**2))
    steep = None
    if options.steep > 0:
        a, b, c = (mesh.faces[:, k] for k in range(3))
        sides = np.column_stack([pair_distance(b, c), pair_distance(c, a), pair_distance(a, b)])
        band = float(options.steep_band) if options.steep_band is not None else 2.0 * h
        steep = Steepness(
            mesh.faces,
            face_areas(sides, mesh.curvature),
            float(np.sin(np.radians(options.steep_deg))),
            float(options.floor) if options.floor is not None else 0.0,
            band,
            float(options.steep) / h**2,
            eps=0.05 * h**2,
        )
    crease = crease_distance(mesh) if steep is not None else None
    rising = _rising(crease, edges, edge_rest, float(options.steep) / h**2) if steep is not None else None

    hinge = None
    if options.hinge > 0:
        fa, fb = quality.interior_edges(mesh.faces)
        hinge = Hinge(mesh.faces, fa, fb, float(options.hinge), eps=0.05 * h**2)

    pinned = select_pins(mesh, list(options.pins))
    movable = np.ones(n, dtype=bool)
    movable[pinned] = False

    schedule = options.schedule
    if start_positions is not None:
        schedule = "none"
    if schedule == "auto":
        schedule = "grow" if (options.solver == "default" and mesh.period is None) else "none"
    start = options.start
    if start == "auto":
        start = "revolution" if mesh.period is not None else ("flat" if schedule == "grow" else "poincare")
    if start not in STARTS:
        raise ValueError(f"unknown start {start!r}; expected auto or one of {', '.join(STARTS)}")

    if options.settle not in ("auto", "on", "off"):
        raise ValueError(f"unknown settle {options.settle!r}; expected auto, on or off")
    # Gravity and a floor are loads the residual does not see: only a minimum of the energy shows them.
    settle = options.settle == "on" or (options.settle == "auto" and (options.gravity != 0 or options.floor is not None) and steep is None)

    deadline = t0 + float(options.time_limit_s)
    minimise = SOLVERS[SOLVER_OF[options.solver]]
    budget = {"left": int(options.max_iterations), "used": 0}
    state: dict[str, float | None] = {"fraction": 0.0}
    settling = {"on": False}
    report = _report_fn(progress, t0, lambda: state["fraction"], lambda: settling["on"], int(options.settle_window))

    def relax(
        x: np.ndarray, placed: np.ndarray, free: np.ndarray, max_iterations: int | None = None, tighter: float = 1.0, settle: bool = False
    ) -> SolveResult:
        is_free = np.zeros(n, dtype=bool)
        is_free[free] = True
        on = placed[springs.i] & placed[springs.j]
        touch = on & (is_free[springs.i] | is_free[springs.j])
        terms: list = [springs.subset(touch)]
        if hinge is not None:
            terms.append(hinge.subset_faces(placed[mesh.faces].all(axis=1), is_free))
        if steep is not None:
            terms.append(steep.subset_faces(placed[mesh.faces].all(axis=1) & is_free[mesh.faces].any(axis=1)))
        if rising is not None:
            terms.append(rising.subset(placed[rising.i] & placed[rising.j] & (is_free[rising.i] | is_free[rising.j])))
        if options.repulsion > 0:
            if kind == "barrier":  # the floors hold from the first ring: the gap follows the extent as it grows
                _update_gap(rep, x[placed], options, h)
            terms.append(repulsion_term(x, placed))
        for t in extra_terms:
            if isinstance(t, Gravity):
                terms.append(Gravity(np.where(placed, t.weight, 0.0)))
            else:
                terms.append(t)
        emask = placed[edges[:, 0]] & placed[edges[:, 1]] & (is_free[edges[:, 0]] | is_free[edges[:, 1]])
        cap = budget["left"] if max_iterations is None else min(budget["left"], max_iterations)
        stop = Stop(edges[emask], edge_rest[emask], tighter * options.rms, tighter * options.max, max(cap, 0), deadline)
        if settle:
            stop.settle, stop.settle_rtol, stop.settle_window = True, float(options.settle_rtol), int(options.settle_window)
            # the sheet is placed: what is left has no known length (the status line says how the energy falls)
            state["fraction"], settling["on"] = None, True
        # settling: L-BFGS from the projected Hessian bends and swings the whole sheet where plain L-BFGS
        # creeps (and where the Laplacian, which resists bending as much as stretching, takes ten times the steps)
        extra = {"precondition": "hessian"} if settle and SOLVER_OF[options.solver] == "lbfgs" else {}
        res = minimise(Energy(terms), x, free, stop, floor_z=options.floor, report=report, **extra)
        budget["left"] -= res.iterations
        budget["used"] += res.iterations
        x[:] = res.x
        fold["relaxations"] += 1
        if fold_auto and fold["value"] == 0.0 and _tight_fold(x, free, rep["gap"], fold_min, pair_distance):
            fold.update(value=FOLD_AUTO, at=fold["relaxations"])
        return res

    results: list[SolveResult] = []
    if schedule == "grow":
        source = _growth_source(mesh, pinned)
        dist = intrinsic.graph_distance(n, edges, edge_rest, source)
        if start == "flat":
            x0 = _core_positions(mesh, source, rng)
            if steep is not None and len(source) == 1:
                x0 = _folded(x0, x0[source[0]], options.steep_deg, steep.floor)
        else:
            x0 = STARTS[start](mesh, rng)
        growth = Growth(ring_width=options.ring_width, window=options.window, core=max(0.5, 3 * h) if len(source) == 1 else max(options.ring_width, 2 * h))

        def on_ring(radius: float, placed: int) -> None:
            state["fraction"] = placed / n

        x, results = grow(
            x0,
            dist,
            edges,
            edge_rest,
            mesh.faces,
            pair_distance,
            lambda x, placed, free: relax(x, placed, free, options.ring_iterations, options.ring_tolerance),
            movable,
            growth,
            options.floor,
            out_of_time=lambda: time.monotonic() > deadline or budget["left"] <= 0,
            on_ring=on_ring,
        )
        state["fraction"] = 1.0
        _update_gap(rep, x, options, h)
        results.append(relax(x, np.ones(n, bool), np.nonzero(movable)[0], settle=settle))
    elif schedule == "none":
        x = STARTS[start](mesh, rng) if start_positions is None else np.array(start_positions, dtype=np.float64, copy=True).reshape(n, 3)
        if start_positions is not None:
            start = "given"
        state["fraction"] = None
        results.append(relax(x, np.ones(n, bool), np.nonzero(movable)[0], settle=settle))
    else:
        raise ValueError(f"unknown schedule {schedule!r}; expected auto, grow or none")
    # The hinge trades a little length error for smoothness; where it keeps the
    # residual above tolerance, soften it tenfold (up to three times) and polish.
    # The printable walls' terms trade length error for steepness in the same way: softened with the
    # hinge, they keep the shape they have made while the lengths come back within tolerance.
    softened = 0
    softens = hinge is not None or steep is not None
    while softens and results[-1].stop_reason == "stalled" and softened < 3 and time.monotonic() < deadline and budget["left"] > 0:
        if hinge is not None:
            hinge = Hinge(hinge.faces, hinge.fa, hinge.fb, hinge.weight / 10, hinge.eps)
        if steep is not None:
            steep = replace(steep, weight=steep.weight / 10)
            rising = replace(rising, weight=rising.weight / 10) if rising is not None else None
        softened += 1
        results.append(relax(x, np.ones(n, bool), np.nonzero(movable)[0], settle=settle))

    # Pairs that started a relaxation below their floor (placed there, or the gap grew with the print's
    # extent) were only pushed out from where they were: relax again until none starts below.
    rounds = 0
    # (A fold: auto that came on in the last relaxation has not held anything yet: one more, at least.)
    while kind == "barrier" and options.repulsion > 0 and (state_rep["lowered"] or fold["at"] == fold["relaxations"]) and rounds < BARRIER_ROUNDS:
        if time.monotonic() > deadline or budget["left"] <= 0:
            break
        rounds += 1
        results.append(relax(x, np.ones(n, bool), np.nonzero(movable)[0], settle=settle))

    final = results[-1]
    emb = _finish(mesh, x, final, budget["used"], t0, options, rep["gap"], EXCLUSION_GAPS * rep["gap"], pair_distance, schedule, start)
    emb.info["hinge_final"] = 0.0 if hinge is None else float(hinge.weight)
    emb.info["repulsion_kind"] = kind
    emb.info["barrier_rounds"] = rounds
    emb.info["barrier_lowered"] = int(state_rep["lowered"])
    emb.info["fold"] = fold["value"]
    emb.info["fold_from_relaxation"] = None if fold["at"] < 0 else int(fold["at"]) + 1  # the first relaxation it held
    return emb


def _tight_fold(x: np.ndarray, free: np.ndarray, gap: float, fold_min: float, pair_distance) -> bool:
    """Whether two ``free`` vertices from ``fold_min`` to the far pairs' exclusion apart on the surface are
    closer in space than :data:`FOLD_AUTO` times that distance (``fold: auto``'s cue: at 0.5, the check
    stage's rule for far apart)."""
    exclusion = EXCLUSION_GAPS * gap
    if len(free) < 2 or exclusion <= fold_min:
        return False
    pairs, apart = pairs_within(x, free, FOLD_AUTO * exclusion, fold_min, pair_distance)
    near = apart < exclusion
    d = x[pairs[near, 0]] - x[pairs[near, 1]]
    return bool(np.any(np.einsum("ij,ij->i", d, d) < (FOLD_AUTO * apart[near]) ** 2))


def _update_gap(rep: dict, x: np.ndarray, options: EmbedOptions, h: float) -> None:
    """With only the print's size known, the scale (and so the gap in hyperbolic units) follows from the extent."""
    if options.gap is None and options.gap_mm and options.size_mm:
        extent = float(np.max(np.ptp(x, axis=0)))
        if extent > 0:
            rep["gap"] = max(h, float(options.gap_mm) * extent / float(options.size_mm))


def _finish(mesh, x, final: SolveResult, iterations: int, t0: float, options: EmbedOptions, gap, exclusion, pair_distance, schedule, start) -> Embedding:
    residual = quality.relative_residual(x, mesh.springs, mesh.rest)
    rms, mx = quality.rms_max(residual[mesh.spring_kind == EDGE])
    dihedral = quality.dihedral_deg(x, mesh.faces)
    extent = float(np.max(np.ptp(x, axis=0))) if len(x) else 0.0
    scale = options.scale_mm
    if scale is None and options.size_mm is not None and extent > 0:
        scale = float(options.size_mm) / extent
    clearance = quality.min_far_distance(x, exclusion, pair_distance, radius=2 * exclusion)
    info = {
        "residual_rms": rms,
        "residual_max": mx,
        "seconds": time.monotonic() - t0,
        "iterations": int(iterations),
        "stop_reason": final.stop_reason,
        "solver": options.solver,
        "minimiser": SOLVER_OF[options.solver],
        "schedule": schedule,
        "start": start,
        "dihedral_p99_deg": float(np.percentile(dihedral, 99)) if len(dihedral) else 0.0,
        "dihedral_max_deg": float(dihedral.max()) if len(dihedral) else 0.0,
        "gap": float(gap),
        "exclusion": float(exclusion),
        "min_clearance": clearance,
        "min_clearance_mm": None if (clearance is None or scale is None) else clearance * scale,
        "scale_mm": scale,
        "extent": extent,
        "n_vertices": int(mesh.n_vertices),
    }
    return Embedding(positions=x, residual=residual, info=info)
