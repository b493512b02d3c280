"""The barrier repulsion: far-apart parts of the surface never come closer than the gap, whatever presses them."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.embedding.driver import EmbedOptions, embed
from fabkit.embedding.energy import Energy
from fabkit.embedding.repulsion import BarrierRepulsion
from fabkit.embedding.solvers import Stop, lbfgs
from fabkit.surfaces import disk, generate

from test_embed_closed_forms import _folded_sheet


def _far(a, b):
    """Every pair is far apart on the surface."""
    return np.full(len(a), 10.0)


def _pair(distance: float) -> np.ndarray:
    return np.array([[0.0, 0.0, 0.0], [distance, 0.0, 0.0]])


def test_the_barrier_is_infinite_at_the_floor_and_zero_beyond_its_band():
    gap = 1.0
    term = BarrierRepulsion(gap, 0.5, 1.0, _far, _pair(2.0), width=0.5)
    assert term.value_grad(_pair(1.6))[0] == 0.0  # beyond gap + half a gap
    e, g = term.value_grad(_pair(1.2))
    assert 0 < e < np.inf and g[0, 0] > 0 > g[1, 0]  # pushes the two apart
    assert term.value_grad(_pair(1.0))[0] == np.inf
    assert term.value_grad(_pair(0.5))[0] == np.inf


def test_the_step_stops_where_two_vertices_would_meet_the_floor():
    """Two vertices 1.5 apart closing at speed 2 reach the floor of 1 at t = 0.25 (closed form)."""
    term = BarrierRepulsion(1.0, 0.5, 1.0, _far, _pair(1.5))
    dx = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    assert term.max_step(_pair(1.5), dx) == pytest.approx(0.25, rel=1e-12)
    # passing by at a miss distance of 1.2 never reaches the floor, nor does moving apart: no bound
    x = np.array([[0.0, 0.0, 0.0], [3.0, 1.2, 0.0]])
    assert term.max_step(x, np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]), 3.0) == np.inf
    assert term.max_step(_pair(1.5), -dx, 3.0) == np.inf


def test_a_long_step_is_walked_in_pieces_and_stops_at_a_pair_first_listed_far_along_it():
    """Two vertices 5 gaps apart closing at speed 2: far outside the neighbour list at the start (1.9 gaps),
    they meet the floor of 1 at t = 2, which the walk (pieces of 0.4 gaps' move) finds exactly."""
    term = BarrierRepulsion(1.0, 0.5, 1.0, _far, _pair(5.0))
    assert len(term._pairs) == 0
    dx = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    assert term.max_step(_pair(5.0), dx, 3.0) == pytest.approx(2.0, rel=1e-12)
    assert term.max_step(_pair(5.0), dx, 1.5) == np.inf  # not within the step asked about


def test_with_fold_a_pair_near_on_the_surface_keeps_a_floor_in_proportion_to_that_distance():
    """A pair 1.0 apart on the surface, inside the far pairs' exclusion of 3: unheld without ``fold``; with
    ``fold`` 0.5 its floor is 0.5 (the gap of 1.0 is more), and a pair nearer on the surface than ``fold_min``
    stays unheld."""
    def near(a, b):
        return np.full(len(a), 1.0)

    plain = BarrierRepulsion(1.0, 3.0, 1.0, near, _pair(0.8))
    assert len(plain._pairs) == 0 and plain.value_grad(_pair(0.4))[0] == 0.0
    term = BarrierRepulsion(1.0, 3.0, 1.0, near, _pair(0.8), fold=0.5, fold_min=0.9)
    assert term._floor.tolist() == [0.5]
    assert term.value_grad(_pair(0.8))[0] == 0.0  # beyond floor + half a floor
    e, g = term.value_grad(_pair(0.6))
    assert 0 < e < np.inf and g[0, 0] > 0 > g[1, 0]
    assert term.value_grad(_pair(0.5))[0] == np.inf
    dx = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    assert term.max_step(_pair(0.8), dx) == pytest.approx(0.15, rel=1e-12)  # 0.8 - 2 t = 0.5
    # a far pair keeps the whole gap beside it
    far = BarrierRepulsion(1.0, 3.0, 1.0, _far, _pair(1.4), fold=0.5, fold_min=0.9)
    assert far._floor.tolist() == [1.0]
    nearest = BarrierRepulsion(1.0, 3.0, 1.0, near, _pair(0.8), fold=0.5, fold_min=1.5)
    assert len(nearest._pairs) == 0


def test_a_pair_that_starts_too_close_gets_its_own_floor_and_is_pushed_out():
    x0 = _pair(0.5)
    term = BarrierRepulsion(1.0, 0.5, 1.0, _far, x0)
    assert term.lowered == 1
    e0, _ = term.value_grad(x0)
    assert np.isfinite(e0) and e0 > 0
    stop = Stop(np.array([[0, 1]]), np.array([100.0]), 0.0, 0.0, 200)  # a tolerance never met: run the budget
    res = lbfgs(Energy([term]), x0, np.array([0, 1]), stop)
    r = float(np.linalg.norm(res.x[1] - res.x[0]))
    assert r > 0.5 * 1.1, r  # pushed out of the floor of 0.45 it started above


def test_a_flap_that_starts_inside_the_gap_ends_outside_it():
    """A folded flat sheet whose flap lies 0.24 above its base, with a gap of 0.3.

    Every far pair starts below its floor; each relaxation pushes them out
    from where they were, and the relaxations go on until none starts
    below, so the embedding ends with the whole gap.
    """
    m = generate(disk.Section(radius=1.0, curvature=0, edge_length=0.1))
    gap = 0.3
    x0, _ = _folded_sheet(m, height=0.12)
    opts = dict(solver="lbfgs", gap=gap, rms=1e-3, max=2e-2, hinge=0.0, bending=0.0, max_iterations=3000, time_limit_s=600)
    emb = embed(m, EmbedOptions(**opts), start_positions=x0)
    assert emb.info["repulsion_kind"] == "barrier"
    assert emb.info["barrier_rounds"] >= 1 and emb.info["barrier_lowered"] == 0
    assert emb.info["min_clearance"] >= gap, emb.info["min_clearance"]
    assert emb.info["residual_rms"] <= 1e-3



def test_with_fold_no_pair_a_few_edges_apart_on_the_sheet_ends_closer_than_half_that_in_space():
    """A flat sheet folded over itself by a crease of radius 0.06, with a gap of 0.3 and no bending resistance.

    Across the crease, points 0.2 to 0.9 apart on the sheet (inside the far
    pairs' exclusion of three gaps) start as close as 0.4 times their floor.
    Without ``fold`` nothing holds them and hundreds end below half their
    distance on the sheet; with ``fold`` 0.5 none does, and nothing crosses.
    """
    from scipy.spatial import cKDTree

    from fabkit.embedding import intrinsic
    from fabkit.embedding.driver import EXCLUSION_GAPS
    from fabkit.mesh import EDGE
    from fabkit.meshops.intersect import intersecting_pairs

    m = generate(disk.Section(radius=1.0, curvature=0, edge_length=0.1))
    gap = 0.3
    x0, _ = _folded_sheet(m, height=0.12)
    h = float(np.median(m.rest[m.spring_kind == EDGE]))

    def below_floor(x):
        pairs = cKDTree(x).query_pairs(gap, output_type="ndarray")
        apart = intrinsic.distance(m.uv[pairs[:, 0]], m.uv[pairs[:, 1]], m.model, m.period)
        held = apart >= 2.0 * h
        floor = np.where(apart >= EXCLUSION_GAPS * gap, gap, np.minimum(gap, 0.5 * apart))
        r = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
        return int(np.count_nonzero(r[held] < floor[held]))

    assert below_floor(x0) > 1000
    opts = dict(solver="lbfgs", gap=gap, rms=1e-3, max=2e-2, hinge=0.0, bending=0.0, max_iterations=3000, time_limit_s=600)
    plain = embed(m, EmbedOptions(**opts), start_positions=x0)
    assert below_floor(plain.positions) > 100
    held = embed(m, EmbedOptions(fold=0.5, **opts), start_positions=x0)
    assert held.info["stop_reason"] == "converged" and held.info["barrier_lowered"] == 0
    assert below_floor(held.positions) == 0
    assert len(intersecting_pairs(held.positions, np.asarray(m.faces))) == 0


def test_fold_auto_comes_on_only_after_a_relaxation_that_ends_with_a_tight_fold():
    """``fold: auto`` watches the pairs ``fold`` would hold (two edges to three gaps apart on the surface).

    A flat sheet has none closer than half its distance on the sheet, the
    crease-folded sheet has thousands. A radius-2 disk's growth never folds
    that tight, so with ``auto`` its embedding is the one without ``fold``,
    bit for bit; from the folded sheet ``fold`` comes on after the first
    relaxation, holds from the second, and nothing crosses.
    """
    from fabkit.embedding import intrinsic
    from fabkit.embedding.driver import FOLD_AUTO, _tight_fold
    from fabkit.mesh import EDGE
    from fabkit.meshops.intersect import intersecting_pairs

    m = generate(disk.Section(radius=1.0, curvature=0, edge_length=0.1))
    gap = 0.3
    h = float(np.median(m.rest[m.spring_kind == EDGE]))

    def pair_distance(a, b):
        return intrinsic.distance(m.uv[a], m.uv[b], m.model, m.period)

    everyone = np.arange(m.n_vertices)
    flat = np.column_stack([m.uv, np.zeros(m.n_vertices)])
    x0, _ = _folded_sheet(m, height=0.12)
    assert not _tight_fold(flat, everyone, gap, 2.0 * h, pair_distance)
    assert _tight_fold(x0, everyone, gap, 2.0 * h, pair_distance)

    opts = dict(solver="lbfgs", gap=gap, rms=1e-3, max=2e-2, hinge=0.0, bending=0.0, max_iterations=3000, time_limit_s=600)
    folded = embed(m, EmbedOptions(fold="auto", **opts), start_positions=x0)
    assert folded.info["fold"] == FOLD_AUTO and folded.info["fold_from_relaxation"] == 2
    assert folded.info["barrier_rounds"] >= 1
    assert len(intersecting_pairs(folded.positions, np.asarray(m.faces))) == 0

    d = generate(disk.Section(radius=2.0, edge_length=0.12))
    auto, off = embed(d, EmbedOptions(fold="auto", seed=0)), embed(d, EmbedOptions(seed=0))
    assert auto.info["fold"] == 0.0 and auto.info["fold_from_relaxation"] is None
    assert np.array_equal(auto.positions, off.positions)


def test_an_unknown_fold_is_refused():
    m = generate(disk.Section(radius=1.0, edge_length=0.2))
    with pytest.raises(ValueError, match="fold"):
        embed(m, EmbedOptions(fold="sometimes"))
