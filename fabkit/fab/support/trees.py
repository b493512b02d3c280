"""Tree supports: thin tips under the model, branches that merge on their way down, few trunks on the bed.

A straight strut under every support point makes a forest: a ruffled disk
needs a thousand, each an island on every layer (slow to slice, slow to
print, a scar where it touches the model below). A tree holds the same
points with a few trunks. :func:`plan_trees` grows them top down, layer by
layer of ``step_mm``:

1. each support point gets a tip: a short cone (the head) from a thin
   contact, sunk into the model, down to a branch of ``branch_mm``;
2. at every step each branch moves down and sideways, at most
   ``angle_deg`` from the vertical: towards its nearest neighbour within
   ``merge_mm`` (so that branches meet and merge), else straight down;
3. a move that would bring the branch within ``clearance_mm`` of the model
   is replaced by the best one of a fan of directions that keeps clear; a
   branch with no clear move lands on the model below (a tip into its
   upper face), which the report counts;
4. branches that touch merge into one whose radius cubed is the sum of
   theirs (Murray's law; up to ``trunk_mm``); a branch thickens by ``growth``
   per mm it descends;
5. a branch ends on the bed (a flared foot) or in the base.

Distances to the model come from a k-d tree of points spread over its
surface (``sample_mm`` apart), so a branch keeps ``clearance_mm`` less about
half that spacing. The result is a set of :class:`Tree` segments;
:func:`tree_parts` turns them into closed tubes (one per unbranched run)
and balls at the joints, to be united with the model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class TreeOptions:
    """Dimensions of tree supports, mm, and how they grow.

    Attributes
    ----------
    tip_mm : diameter of the contact where a tip touches the model
    branch_mm : diameter of a branch just below its head
    trunk_mm : largest diameter a branch reaches
    growth : diameter gained per mm a branch descends
    angle_deg : steepest lean of a branch from the vertical, degrees
    clearance_mm : air kept between a branch and the model
    head_mm : length of the cone from the contact to the branch
    step_mm : height of one step of the growth
    merge_mm : branches closer than this (horizontally) grow towards each other
    foot_mm : height of the flared foot on the bed
    sample_mm : spacing of the points on the model's surface that distances are measured to
    segments : sides of a branch's polygonal section
    """

    tip_mm: float = 0.6
    branch_mm: float = 1.0
    trunk_mm: float = 3.5
    growth: float = 0.02
    angle_deg: float = 44.0
    clearance_mm: float = 1.2
    head_mm: float = 1.5
    step_mm: float = 1.0
    merge_mm: float = 25.0
    foot_mm: float = 1.0
    sample_mm: float = 0.6
    segments: int = 8


@dataclass
class Tree:
    """Tree supports as a graph of nodes joined by segments.

    Attributes
    ----------
    points : (n, 3) float64, mm
        Nodes: contacts, steps, joints, feet.
    radius : (n,) float64, mm
        The branch's radius at each node.
    edges : (e, 2) int64
        Segments, from the upper node to the lower.
    tips : (k,) int64
        Nodes where a branch touches the model from below (its contact).
    ends : dict
        Node -> what the branch ends in: ``"bed"``, ``"base"`` or ``"model"``.
    held : (k, 3) float64, mm
        The support points the tips hold.
    """

    points: np.ndarray
    radius: np.ndarray
    edges: np.ndarray
    tips: np.ndarray
    ends: dict = field(default_factory=dict)
    held: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))

    def __len__(self) -> int:
        return len(self.tips)

    def landing(self) -> dict:
        """How many branches end on the bed, in the base and on the model."""
        out = {"bed": 0, "base": 0, "model": 0}
        for kind in self.ends.values():
            out[kind] += 1
        return out


class _Obstacle:
    """Distance from points to the model's surface, by a k-d tree of surface samples."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, sample_mm: float):
        from scipy.spatial import cKDTree

        from fabkit.fab.support.struts import _area_samples
        from fabkit.fab.support.orient import face_areas_normals

        area, normals = face_areas_normals(vertices, faces)
        pts, _, face = _area_samples(vertices, faces, area, spacing_mm=4.0 * sample_mm, return_faces=True)
        self.points = pts
        self.normals = normals[face]  #: (s, 3): the outward normal of the face each sample lies on
        self.tree = cKDTree(self.points)

    def distance(self, p: np.ndarray) -> np.ndarray:
        d, _ = self.tree.query(np.asarray(p, np.float64).reshape(-1, 3))
        return d

    def nearest(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d, i = self.tree.query(np.asarray(p, np.float64).reshape(-1, 3))
        return d, self.points[i]


#: How far round a branch that cannot keep clear the model is searched for a place to land, mm.
LANDING_SEARCH_MM = 15.0

#: A branch lands only on faces whose normal rises at least this much (z component).
UP_FACING = 0.3

#: How far a branch ending in the base runs into it, mm.
BASE_OVERLAP_MM = 0.4

#: A support point less than this (mm) above the model below bridges the gap: no tip.
MIN_GAP_MM = 0.3


class _Reach:
    """Per layer, the cells of a grid over the bed from which a branch can still get down.

    A cell of layer k is free when no surface sample of the model lies within
    ``radius`` of it (about the layer's height), and reaches down when it is
    free and a cell of layer k - 1 within one step's lean (``reach``) does; on
    the bed every free cell does, and a cell inside the base always does (a
    branch ends there). This is the branches' lookahead: one that stays in
    reaching cells never gets caught under a fold with no way down, and one
    that cannot find such a cell has none (it lands on the model).
    """

    def __init__(self, obstacle: "_Obstacle", ground, step: float, reach: float, radius: float, res: float, top: float):
        from scipy import ndimage

        pts = obstacle.points
        lo = pts[:, :2].min(axis=0) - 30.0
        hi = pts[:, :2].max(axis=0) + 30.0
        self.lo, self.res, self.step = lo, res, step
        n = np.ceil((hi - lo) / res).astype(int) + 1
        self.shape = (int(n[0]), int(n[1]))
        gx = lo[0] + res * np.arange(self.shape[0])
        gy = lo[1] + res * np.arange(self.shape[1])
        cx, cy = np.meshgrid(gx, gy, indexing="ij")
        cells = np.column_stack([cx.ravel(), cy.ravel()])
        levels = int(np.floor(top / step)) + 2
        grow = _disk(radius / res)
        lean = _disk(reach / res)
        order = np.argsort(pts[:, 2])
        zs = pts[order, 2]
        ij = np.floor((pts[order, :2] - lo) / res + 0.5).astype(int)
        self.ok = np.zeros((levels,) + self.shape, bool)
        below = None
        for k in range(levels):
            z = k * step
            a, b = np.searchsorted(zs, [z - radius, z + radius])
            hit = np.zeros(self.shape, bool)
            if b > a:
                hit[ij[a:b, 0], ij[a:b, 1]] = True
                hit = ndimage.binary_dilation(hit, structure=grow)
            free = ~hit
            if ground is not None:
                inside = np.asarray(ground(np.column_stack([cells, np.full(len(cells), z)])), bool).reshape(self.shape)
            else:
                inside = np.zeros(self.shape, bool)
            if below is None:
                here = free | inside
            else:
                here = (ndimage.binary_dilation(below, structure=lean) & free) | inside
            self.ok[k] = here
            below = here

    def reaches(self, xy: np.ndarray, z: float) -> np.ndarray:
        """(j,) bool: whether each point (j, 2) at height ``z`` can still get down."""
        k = int(np.clip(np.round(z / self.step), 0, len(self.ok) - 1))
        ij = np.floor((np.asarray(xy, np.float64).reshape(-1, 2) - self.lo) / self.res + 0.5).astype(int)
        inside = (ij[:, 0] >= 0) & (ij[:, 1] >= 0) & (ij[:, 0] < self.shape[0]) & (ij[:, 1] < self.shape[1])
        out = np.ones(len(ij), bool)  # off the grid: far from the model, free
        out[inside] = self.ok[k, ij[inside, 0], ij[inside, 1]]
        return out


def _disk(r_cells: float) -> np.ndarray:
    n = int(np.ceil(r_cells))
    i, j = np.mgrid[-n : n + 1, -n : n + 1]
    return i * i + j * j <= r_cells * r_cells + 1e-9


def _fan(n: int = 24) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([np.cos(a), np.sin(a)])


def plan_trees(
    vertices: np.ndarray,
    faces: np.ndarray,
    points: np.ndarray,
    *,
    model=None,
    ground=None,
    options: TreeOptions = TreeOptions(),
    progress=None,
) -> Tree:
    """Grow trees from the support ``points`` down to the bed, the base or, where nothing else reaches, the model.

    Parameters
    ----------
    vertices : (n, 3) float64, mm, print coordinates (z up, the bed at z = 0)
    faces : (m, 3) int64
    points : (k, 3) float64, mm
        Points of the model's underside to hold.
    model : manifold3d.Manifold, optional
        The model, to find where a blocked branch meets it below (else the
        nearest surface sample under the branch is used).
    ground : callable, optional
        ``ground(points (j, 3)) -> (j,) bool``: points inside the base (a
        branch reaching one ends there).
    options : TreeOptions
    progress : fabkit.progress.Progress, optional
    """
    o = options
    V = np.asarray(vertices, np.float64)
    obstacle = _Obstacle(V, np.asarray(faces, np.int64), o.sample_mm)
    P = np.asarray(points, np.float64).reshape(-1, 3)
    order = np.argsort(-P[:, 2], kind="stable")
    P = P[order]
    nodes: list[np.ndarray] = []
    radius: list[float] = []
    edges: list[tuple[int, int]] = []
    ends: dict[int, str] = {}
    tips: list[int] = []
    held: list[np.ndarray] = []

    def node(p, r) -> int:
        nodes.append(np.asarray(p, np.float64))
        radius.append(float(r))
        return len(nodes) - 1

    step = o.step_mm
    tan_lean = np.tan(np.radians(o.angle_deg))
    reach = step * tan_lean
    fan = _fan()
    depth = 0.5 * o.tip_mm  # the contact sinks this far into the model
    r_branch, r_trunk = 0.5 * o.branch_mm, 0.5 * o.trunk_mm
    lookahead = _Reach(  # cells a third of a step's lean: the map's moves are as long as the branches'
        obstacle, ground, step, reach, r_branch + o.clearance_mm, min(o.sample_mm, reach / 3.0), float(V[:, 2].max()) if len(V) else 0.0
    )

    # active branches: their current node, position, radius, and steps left before they must keep clear
    act_node: list[int] = []
    act_pos: list[np.ndarray] = []
    act_r: list[float] = []
    act_free: list[int] = []
    feet: list[tuple[np.ndarray, float]] = []

    def inside_base(p: np.ndarray) -> np.ndarray:
        if ground is None:
            return np.zeros(len(p), bool)
        return np.asarray(ground(p), bool)

    def model_below(p: np.ndarray) -> float:
        """Height of the model's surface straight below ``p`` (-inf where there is none, +inf where ``p`` is in it)."""
        if model is not None:
            hits = model.ray_cast((p[0], p[1], p[2] - 1e-3), (p[0], p[1], -1.0))
            if len(hits) % 2:  # starts inside: a point where the model meets a wall below it, held already
                return np.inf
            return max((h.position[2] for h in hits), default=-np.inf)
        near = obstacle.points[obstacle.tree.query_ball_point(p, 10.0 * o.step_mm)]
        near = near[(np.linalg.norm(near[:, :2] - p[:2], axis=1) < o.sample_mm) & (near[:, 2] < p[2] - 1e-3)]
        return float(near[:, 2].max()) if len(near) else -np.inf

    def contact_inside(p: np.ndarray, target: np.ndarray) -> bool:
        """Whether a tip from ``p`` into ``target`` has the low side of its contact inside the model.

        The contact is a ring of the tip's radius ``depth`` past ``target``
        along the tip, square to it; leaning, its lowest point is on its downhill side.
        """
        if model is None:
            return True
        u = (target - p) / max(float(np.linalg.norm(target - p)), 1e-12)
        w = np.array([0.0, 0.0, -1.0]) + u[2] * u  # straight down, square to the tip
        nw = float(np.linalg.norm(w))
        low = target + depth * u + (0.5 * o.tip_mm / nw) * w if nw > 1e-9 else target + depth * u
        return model_below(low + np.array([0.0, 0.0, 1e-3])) == np.inf

    def land_on_model(i_node: int, p: np.ndarray, r: float) -> None:
        """End a branch that cannot keep clear on the model below it: a tip into its upper face.

        Straight down where the model lies under it; else towards the nearest
        point of the model below, within the lean if one is; with no model
        below at all, straight on down to the bed.
        """
        z_hit = model_below(p)
        if z_hit == np.inf:  # a branch inside the model (it cannot be): stand it where it is
            z_hit = p[2] - o.head_mm
        if np.isfinite(z_hit):
            target = np.array([p[0], p[1], z_hit])
        else:
            js = np.asarray(obstacle.tree.query_ball_point(p, LANDING_SEARCH_MM), dtype=np.int64)
            # a tip lands on a face that looks up, or it would pass through the wall and out beneath it
            js = js[obstacle.normals[js, 2] > UP_FACING]
            near = obstacle.points[js]
            drop = p[2] - near[:, 2]
            near, drop = near[drop > 1e-3], drop[drop > 1e-3]
            if not len(near):
                finish(i_node, p, r, False)
                return
            run = np.linalg.norm(near[:, :2] - p[:2], axis=1)
            within = run <= drop * np.tan(np.radians(o.angle_deg))
            if not within.any():
                # nothing within the lean: a stub out sideways would hang in mid air (its underside an
                # island); nothing lies straight below either, so the branch goes on down to the bed
                finish(i_node, p, r, False)
                return
            pool = np.flatnonzero(within)
            pool = pool[np.argsort(np.hypot(run[pool], drop[pool]), kind="stable")]
            # the nearest whose contact lies in the model: by a sheet's rim a leaning tip's
            # low side comes out beneath the rim, in mid air (its first layer an island)
            good = next((k for k in pool if contact_inside(p, near[k])), None)
            if good is None:
                finish(i_node, p, r, False)
                return
            target = near[good]
        u = target - p
        length = float(np.linalg.norm(u))
        u = u / max(length, 1e-12)
        head = min(o.head_mm, length)
        a = node(target - head * u, r)
        edges.append((i_node, a))
        b = node(target + depth * u, 0.5 * o.tip_mm)
        edges.append((a, b))
        ends[b] = "model"

    def finish(i_node: int, p: np.ndarray, r: float, into_base: bool) -> None:
        if into_base:  # run on into the base, above the bed
            b = node((p[0], p[1], max(p[2] - BASE_OVERLAP_MM, 0.5 * BASE_OVERLAP_MM)), r)
            edges.append((i_node, b))
            ends[b] = "base"
            return
        foot_r = 2.0 * r
        for q, rq in feet:  # feet on the bed stay apart: where two would meet in its plane, slivers
            gap = np.linalg.norm(q[:2] - p[:2]) - rq - 0.2
            foot_r = min(foot_r, max(gap, r))
        a = i_node
        if p[2] > o.foot_mm + 1e-6:
            a = node((p[0], p[1], o.foot_mm), r)
            edges.append((i_node, a))
        b = node((p[0], p[1], 0.0), foot_r)
        edges.append((a, b))
        ends[b] = "bed"
        feet.append((np.array([p[0], p[1], 0.0]), foot_r))

    # Tips: each point gets its contact and head; the branch below joins the sweep at the next level.
    # A point with a sheet of the model close below it gets a short strut onto that sheet instead.
    start_level = []
    free = int(np.ceil((o.head_mm + o.clearance_mm) / step))
    for p in P:
        z_below = model_below(p)
        gap = p[2] - z_below
        if gap < MIN_GAP_MM:
            continue  # on a wall going down from it, or close enough above the model to bridge
        t = node(p + np.array([0.0, 0.0, depth]), 0.5 * o.tip_mm)
        tips.append(t)
        held.append(p.copy())
        if gap < 2 * o.head_mm + (free + 1) * step:
            mid = node((p[0], p[1], p[2] - 0.5 * gap), min(r_branch, 0.25 * gap + 0.5 * o.tip_mm))
            edges.append((t, mid))
            b = node((p[0], p[1], z_below - depth), 0.5 * o.tip_mm)
            edges.append((mid, b))
            ends[b] = "model"
            continue
        if p[2] <= o.head_mm + o.foot_mm:  # close over the bed: a cone straight down onto it
            b = node((p[0], p[1], 0.0), r_branch)
            edges.append((t, b))
            ends[b] = "bed"
            feet.append((np.array([p[0], p[1], 0.0]), r_branch))
            continue
        hp = p - np.array([0.0, 0.0, o.head_mm])
        h = node(hp, r_branch)
        edges.append((t, h))
        start_level.append((hp, h))
    levels = np.floor(np.array([hp[2] for hp, _ in start_level]) / step) if start_level else np.zeros(0)
    nxt = 0
    top = int(levels.max()) if len(levels) else -1
    for level in range(top, -1, -1):
        z = level * step
        while nxt < len(start_level) and levels[nxt] >= level:  # new branches join at this level
            hp, h = start_level[nxt]
            nxt += 1
            if hp[2] <= o.foot_mm or inside_base(hp[None])[0]:
                finish(h, hp, r_branch, bool(inside_base(hp[None])[0]))
                continue
            act_node.append(h)
            act_pos.append(hp.copy())
            act_r.append(r_branch)
            act_free.append(free)
        if not act_node:
            continue
        if progress is not None and level % 10 == 0:
            progress.update(f"tree supports: {len(act_node)} branches at z {z:.0f} mm", 1.0 - level / max(top, 1))
        pos = np.array(act_pos)
        rad = np.array(act_r)
        target = pos[:, :2].copy()
        if len(pos) > 1:
            from scipy.spatial import cKDTree

            kd = cKDTree(pos[:, :2])
            d, j = kd.query(pos[:, :2], k=2, distance_upper_bound=o.merge_mm)
            has = np.isfinite(d[:, 1])
            jj = np.where(has, j[:, 1], 0)
            mid = 0.5 * (pos[:, :2] + pos[jj, :2])
            target[has] = mid[has]
        new_pos, alive = [], []
        z_new = max(z - step, o.foot_mm)  # a branch ends on the bed with an upright foot of foot_mm
        for i in range(len(pos)):
            p, r = pos[i], min(r_trunk, rad[i] + 0.5 * o.growth * step)
            # a joint may already lie below this level: it still steps down, a quarter step at least
            z_i = max(min(z_new, p[2] - 0.25 * step), min(o.foot_mm, p[2] - 1e-3))
            reach_i = (p[2] - z_i) * tan_lean
            want = target[i] - p[:2]
            dist = np.linalg.norm(want)
            move = want if dist <= reach_i else want * (reach_i / dist)
            if act_free[i] > 0:
                # Still within its own tip's clearance: down, and sideways only where straight
                # down leads under the model with no way on (the map, read where the branch
                # will have left its tip behind).
                cand = np.concatenate([p[None, :2], p[:2] + reach_i * fan])
                q3 = np.column_stack([cand, np.full(len(cand), z_i)])
                z_exit = max(z_i - (act_free[i] - 1) * step, o.foot_mm)
                on = np.flatnonzero(lookahead.reaches(cand, z_exit))
                choice = 0 if (not len(on) or on[0] == 0) else int(on[np.argmin(np.linalg.norm(cand[on] - p[:2], axis=1))])
                act_free[i] -= 1
            else:
                cand = np.concatenate([[p[:2] + move, p[:2]], p[:2] + reach_i * fan, p[:2] + 0.5 * reach_i * fan])
                q3 = np.column_stack([cand, np.full(len(cand), z_i)])
                clear = obstacle.distance(q3) - (r + o.clearance_mm)
                ok = np.flatnonzero((clear >= 0) & lookahead.reaches(cand, z_i))
                if not len(ok):
                    land_on_model(act_node[i], p, r)
                    alive.append(False)
                    new_pos.append(p)
                    continue
                choice = int(ok[np.argmin(np.linalg.norm(cand[ok] - target[i], axis=1) - 1e-3 * clear[ok])])
            q = q3[choice]
            a = node(q, r)
            edges.append((act_node[i], a))
            act_node[i], act_r[i] = a, r
            new_pos.append(q)
            alive.append(True)
        pos = np.array(new_pos)
        # merge branches that now touch
        keep = np.array(alive)
        if keep.sum() > 1:
            from scipy.spatial import cKDTree

            idx = np.flatnonzero(keep)
            kd = cKDTree(pos[idx, :2])
            for a, b in sorted(kd.query_pairs(2.0 * r_trunk)):
                ia, ib = idx[a], idx[b]
                if not (keep[ia] and keep[ib]):
                    continue
                ra, rb = act_r[ia], act_r[ib]
                if np.linalg.norm(pos[ia, :2] - pos[ib, :2]) > 0.5 * (ra + rb):
                    continue
                w = ra * ra / (ra * ra + rb * rb)
                m = w * pos[ia] + (1 - w) * pos[ib]
                run = max(np.linalg.norm(m[:2] - pos[ia, :2]), np.linalg.norm(m[:2] - pos[ib, :2]))
                m[2] = min(pos[ia, 2], pos[ib, 2]) - max(0.5 * step, run / tan_lean)  # below both: neither leans more
                if m[2] <= o.foot_mm:
                    continue  # on the bed's doorstep: each keeps its own foot
                rm = min(r_trunk, float(np.cbrt(ra**3 + rb**3)))  # Murray's law, as in trees and vessels
                if act_free[ia] <= 0 and obstacle.distance(m)[0] < rm + o.clearance_mm:
                    continue
                j = node(m, rm)
                edges.append((act_node[ia], j))
                edges.append((act_node[ib], j))
                act_node[ia], act_r[ia], pos[ia] = j, rm, m
                act_free[ia] = max(act_free[ia], act_free[ib])
                keep[ib] = False
        # branches that reached the bed or the base end there
        done = np.zeros(len(pos), bool)
        if len(pos):
            in_base = inside_base(pos) & keep
            on_bed = (pos[:, 2] <= o.foot_mm + 1e-9) & keep
            for i in np.flatnonzero(in_base | on_bed):
                finish(act_node[i], pos[i], act_r[i], bool(in_base[i]))
                done[i] = True
        stay = keep & ~done
        act_node = [act_node[i] for i in np.flatnonzero(stay)]
        act_pos = [pos[i] for i in np.flatnonzero(stay)]
        act_r = [act_r[i] for i in np.flatnonzero(stay)]
        act_free = [act_free[i] for i in np.flatnonzero(stay)]
    for i in range(len(act_node)):  # none should be left; end any on the bed
        finish(act_node[i], act_pos[i], act_r[i], False)
    return Tree(
        points=np.array(nodes).reshape(-1, 3),
        radius=np.array(radius),
        edges=np.array(edges, dtype=np.int64).reshape(-1, 2),
        tips=np.array(tips, dtype=np.int64),
        ends=ends,
        held=np.array(held).reshape(-1, 3),
    )


#: A joint's ball is this much wider than the branch leaving it, so its surface never meets the tubes' rings ...
JOINT_BALL = 1.08

#: ... and the branches coming into it end this much narrower than they came, inside the one leaving.
JOINT_INNER = 0.9


def chains(tree: Tree) -> list[np.ndarray]:
    """The tree's unbranched runs, each a (k,) path of node indices from top to bottom.

    A run starts at a tip or a joint (a node two or more branches merge
    into) and ends at the next joint or at an end.
    """
    n = len(tree.points)
    child = np.full(n, -1, np.int64)
    parents = np.zeros(n, np.int64)
    for a, b in tree.edges:
        child[a] = b
        parents[b] += 1
    starts = [i for i in range(n) if parents[i] != 1 and child[i] >= 0]
    out = []
    for s in starts:
        path = [s]
        c = child[s]
        while c >= 0:
            path.append(c)
            if parents[c] != 1:
                break
            c = child[c]
        out.append(np.array(path, np.int64))
    return out


#: A run's tube keeps a ring where the branch leaves the straight line (or the linear taper)
#: between the rings kept either side by more than this, mm.
RING_TOLERANCE_MM = 0.05


def _fewer_rings(pts: np.ndarray, r: np.ndarray, tol: float = RING_TOLERANCE_MM) -> np.ndarray:
    """Indices of the nodes of a run that its tube needs: both ends, and where it bends or its taper changes.

    Douglas-Peucker on (x, y, z, r): a node is dropped when the segment between
    the kept nodes either side passes within ``tol`` of it, radius included.
    A straight branch a hundred steps long is then one segment.
    """
    P = np.column_stack([pts, r])
    keep = np.zeros(len(P), bool)
    keep[0] = keep[-1] = True
    stack = [(0, len(P) - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        seg = P[b] - P[a]
        t = np.clip((P[a + 1 : b] - P[a]) @ seg / max(float(seg @ seg), 1e-300), 0.0, 1.0)
        dev = np.linalg.norm(P[a + 1 : b] - (P[a] + t[:, None] * seg), axis=1)
        k = int(np.argmax(dev))
        if dev[k] > tol:
            m = a + 1 + k
            keep[m] = True
            stack += [(a, m), (m, b)]
    return np.flatnonzero(keep)


def _split_at_bends(pts: np.ndarray, r: np.ndarray) -> list[int]:
    """Indices of a path's inner nodes where a tube would fold: its inner side reaches past the next ring."""
    if len(pts) < 3:
        return []
    d = np.diff(pts, axis=0)
    length = np.linalg.norm(d, axis=1)
    u = d / np.maximum(length, 1e-12)[:, None]
    cos_turn = np.clip(np.einsum("ij,ij->i", u[:-1], u[1:]), -1.0, 1.0)
    half = 0.5 * np.arccos(cos_turn)
    reach_in = r[1:-1] * np.tan(half)  # how far the mitred ring's inner side runs back along each segment
    room = 0.5 * np.minimum(length[:-1], length[1:])
    return [k + 1 for k in np.flatnonzero(reach_in > room)]


def tree_parts(tree: Tree, segments: int = 10, phase_deg: float = 0.0) -> list:
    """Closed solids of the tree, in mm: tubes along its unbranched runs and balls at its joints.

    The tubes are :func:`fabkit.meshops.sweep.tube` of a ``segments``-gon scaled to
    the branch's radius at each node. A run is cut where it bends so sharply
    that its tube would fold onto itself; there, as where branches meet, the
    pieces overlap in a ball (:data:`JOINT_BALL` wider than the branch), and
    the piece coming in ends a little narrower (:data:`JOINT_INNER`), inside
    the one going on, so that no two surfaces meet edge on. ``phase_deg``
    turns every section and ball (another union meets the model at other
    points).
    """
    from fabkit.meshops.sweep import tube
    from fabkit.meshops import manifold as m3

    a = np.linspace(0.0, 2 * np.pi, segments, endpoint=False) + np.radians(phase_deg)
    section = np.column_stack([np.cos(a), np.sin(a)])
    parts = []
    n = len(tree.points)
    parents = np.bincount(tree.edges[:, 1], minlength=n) if len(tree.edges) else np.zeros(n, int)
    balls = set(np.flatnonzero(parents >= 2).tolist())

    def above_bed(part):
        """The part, cut at the bed where it reaches below it (else the print would stand on it, lifted off the base)."""
        x0, y0, z0, x1, y1, z1 = part.bounding_box()
        if z0 >= 0.0:
            return part
        size = 2.0 * max(x1 - x0, y1 - y0, z1 - z0) + 1.0
        box = m3.cube((size, size, size)).translate((0.5 * (x0 + x1 - size), 0.5 * (y0 + y1 - size), 0.0))
        return m3.intersection([part, box])

    def add_tube(pts, r):
        d = np.diff(pts, axis=0)
        d = np.concatenate([d[:1], d])
        ref = np.where(np.abs(d[:, 0:1]) < 0.9 * np.linalg.norm(d, axis=1)[:, None], [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        # a thick branch that leans into its foot tilts its last ring: that ring's low side dips below the bed
        parts.append(above_bed(tube(pts, ref, section, r)))

    for path in chains(tree):
        r = tree.radius[path].copy()
        keep = np.r_[True, np.linalg.norm(np.diff(tree.points[path], axis=0), axis=1) > 1e-6]
        path, r = path[keep], r[keep]
        if len(path) < 2:
            continue
        pts = tree.points[path]
        fewer = _fewer_rings(pts, r)
        path, pts, r = path[fewer], pts[fewer], r[fewer]
        cuts = _split_at_bends(pts, r)
        bounds = [0, *cuts, len(path) - 1]
        for lo, hi in zip(bounds[:-1], bounds[1:]):
            rr = r[lo : hi + 1].copy()
            if hi < len(path) - 1 or parents[path[hi]] >= 2:  # into a bend's or a joint's ball
                rr[-1] = JOINT_INNER * min(rr[-1], rr[-2] if len(rr) > 1 else rr[-1])
            add_tube(pts[lo : hi + 1], rr)
        balls.update(int(path[c]) for c in cuts)
    twist = (7.0, 0.0, 0.5 * 360.0 / segments + phase_deg)  # so that no vertex of a ball meets a ring's
    for j in sorted(balls):
        rb = JOINT_BALL * float(tree.radius[j])
        c = tree.points[j]
        parts.append(above_bed(m3.sphere(rb, segments).rotate(twist).translate(tuple(float(x) for x in c))))  # by the bed: stops there
    return parts
