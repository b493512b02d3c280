"""The check stage: self-intersections and clearance at print scale."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.errors import StageFailed
from fabkit.fab.check.surface import require_clearance
from fabkit.fab.check.clearance import clearance
from thicken_samples import as_pipeline, grid_faces, height_field, spherical_cap
from fabkit.stages import check


def _params(**kw):
    p = check.Section(**{k: v for k, v in kw.items() if k in check.Section.model_fields}).model_dump(mode="json")
    p.update({"size_mm": None, "scale_mm": 1.0})
    p.update({k: v for k, v in kw.items() if k not in check.Section.model_fields})
    return p


def _inputs(V, F):
    s, e = as_pipeline(V, F)
    return {"surface": s.to_artifact(), "embed": e.to_artifact()}


def _folded_strip(gap: float, length: float = 20.0, width: float = 4.0, step: float = 0.25):
    """A strip bent into a U: two flat legs ``gap`` apart joined by a half-cylinder of radius gap/2."""
    r = gap / 2
    n_leg = int(round(length / step))
    n_arc = max(4, int(np.ceil(np.pi * r / step)))
    s_leg = np.linspace(0, length, n_leg + 1)
    arc = np.linspace(0, np.pi, n_arc + 1)[1:-1]
    prof = np.r_[
        np.c_[length - s_leg, np.zeros_like(s_leg)],  # lower leg, x from length to 0
        np.c_[-r * np.sin(arc), r - r * np.cos(arc)],  # the bend
        np.c_[s_leg, np.full_like(s_leg, gap)],  # upper leg back out
    ]
    ys = np.arange(0, width + 1e-9, step)
    V = np.array([[x, y, z] for y in ys for (x, z) in prof])
    return V, grid_faces(len(prof), len(ys))


def test_clean_cap_passes():
    V, F = spherical_cap(20.0, 0.8, rings=12)
    art = check.run(_params(), _inputs(V, F), None)
    assert art.info["ok"] is True
    assert art.info["intersecting_pairs"] == 0
    assert art.arrays["pairs"].shape == (0, 2)
    assert art.info["min_clearance_mm"] is None or art.info["min_clearance_mm"] >= 1.6


def test_self_intersecting_surface_fails_and_names_the_key():
    V, F = height_field(np.linspace(0, 10, 21), np.linspace(0, 10, 21), lambda x, y: 0 * x)
    V = V.copy()
    centre = int(np.argmin(np.linalg.norm(V[:, :2] - 5.0, axis=1)))
    # Drag a vertex across its neighbours: the faces around it fold over others.
    V[centre, :2] += (1.6, 0.3)
    V[centre, 2] = 0.0
    with pytest.raises(StageFailed, match="crosses itself") as err:
        check.run(_params(), _inputs(V, F), None)
    assert "embed.repulsion" in err.value.hint and "check.allow" in err.value.hint
    art = check.run(_params(allow=True), _inputs(V, F), None)
    assert art.info["intersecting_pairs"] > 0
    assert art.info["ok"] is False
    assert len(art.info["examples"]) == min(20, art.info["intersecting_pairs"])
    a, b = art.info["examples"][0]["faces"]
    assert len(set(F[a]) & set(F[b])) < 3


def test_fold_closer_than_wall_fails_on_clearance():
    V, F = _folded_strip(gap=1.0)
    c = clearance(V, F, 1.6)
    assert c.min_distance == pytest.approx(1.0, abs=1e-6)
    info = check.run(_params(), _inputs(V, F), None).info
    assert info["min_clearance_mm"] == pytest.approx(1.0, abs=1e-6)
    with pytest.raises(StageFailed, match="1.00 mm close") as err:
        require_clearance(info, 1.6)
    assert "thicken.size_mm" in err.value.hint
    require_clearance(info, 0.9)  # a thinner wall fits
    allowed = check.run(_params(allow=True), _inputs(V, F), None).info
    require_clearance(allowed, 1.6)  # check.allow: true builds anyway


def test_fold_wider_than_wall_passes():
    V, F = _folded_strip(gap=2.5)
    art = check.run(_params(), _inputs(V, F), None)
    assert art.info["ok"] is True
    assert art.info["min_clearance_mm"] == pytest.approx(2.5, abs=1e-6)
    require_clearance(art.info, 1.6)
    with pytest.raises(StageFailed, match="2.50 mm close"):
        require_clearance(art.info, 3.0)


def test_scale_turns_a_fine_fold_into_a_thin_one():
    """The same surface passes at 3 mm per unit and fails at 1 mm per unit (gap 0.8 units)."""
    V, F = _folded_strip(gap=0.8, length=8.0, width=2.0, step=0.1)
    require_clearance(check.run(_params(scale_mm=3.0), _inputs(V, F), None).info, 1.6)
    with pytest.raises(StageFailed):
        require_clearance(check.run(_params(scale_mm=1.0), _inputs(V, F), None).info, 1.6)


def test_wall_beyond_the_measured_distance_is_refused():
    V, F = spherical_cap(20.0, 0.8, rings=12)
    info = check.run(_params(clearance_search_mm=2.0), _inputs(V, F), None).info
    assert info["min_clearance_mm"] is None
    with pytest.raises(StageFailed, match="measured to") as err:
        require_clearance(info, 2.5)
    assert "check.clearance_search_mm" in err.value.hint


def test_params_read_thicken():
    class R:
        check = check.Section()

    from fabkit.stages import thicken

    R.thicken = thicken.Section(thickness_mm=2.0, scale_mm=5.0)
    p = check.params(R)
    assert p["scale_mm"] == 5.0 and p["allow"] is False
    # the wall is the thicken stage's business: a new wall leaves the check's key alone
    R.thicken = thicken.Section(thickness_mm=3.0, scale_mm=5.0)
    assert check.params(R) == p


def test_a_crossing_hint_offers_the_fold_floor_only_where_the_barrier_ran():
    from fabkit.fab.check.surface import _crossing_hint

    assert _crossing_hint({"repulsion_kind": "barrier"}).startswith("embed.fold: auto or 0.5")
    other = _crossing_hint({"repulsion_kind": "cutoff"})
    assert other.startswith("embed.solver: default") and "embed.fold" not in other
