"""The embed stage's glue: section, params (the cache key) and run."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from pydantic import ValidationError

from fabkit.artifact import from_bytes, to_bytes
from fabkit.errors import StageFailed
from fabkit.mesh import Embedding
from fabkit.progress import Progress
from fabkit.stages import embed as stage
from fabkit.surfaces import disk, generate


def _recipe(**thicken):
    from fabkit.stages import thicken as thicken_stage

    return SimpleNamespace(
        embed=stage.Section(),
        surface=SimpleNamespace(kind="disk"),
        thicken=thicken_stage.Section(**{"size_mm": None, "scale_mm": None, "thickness_mm": 1.6, **thicken}),
    )


def test_section_defaults_and_strictness():
    s = stage.Section()
    assert s.solver == "default" and s.bending == 0.01 and s.tolerance.rms == 1e-3 and s.tolerance.max == 2e-2
    assert s.clearance_mm == 0.4 and s.gap_mm == 2.4 and s.gravity == 0 and s.floor is None and s.settle == "auto"
    with pytest.raises(ValidationError):
        stage.Section(solver="newton_raphson")
    with pytest.raises(ValidationError):
        stage.Section(bending="0.01")
    with pytest.raises(ValidationError):
        stage.Section(pins=["middle"])
    assert stage.Section(pins=["boundary_inner", 3]).pins == ["boundary_inner", 3]


def test_params_carry_the_print_but_not_the_wall_thickness():
    p16 = stage.params(_recipe(thickness_mm=1.6, size_mm=120.0))
    p20 = stage.params(_recipe(thickness_mm=2.0, size_mm=120.0))
    assert "thickness_mm" not in p16
    assert p16 == p20  # 1.6 + 0.4 and 2.0 + 0.4 both within gap_mm 2.4
    assert p16["gap_mm_effective"] == 2.4 and p16["size_mm"] == 120.0 and p16["scale_mm"] is None
    p30 = stage.params(_recipe(thickness_mm=3.0))
    assert p30["gap_mm_effective"] == pytest.approx(3.4)


def test_gap_makes_room_for_ridges_and_struts():
    """The repulsion's gap is the wall across the surface plus the clearance: ridges on facing walls can meet."""
    from fabkit.recipe import load_recipe

    def gap(**thicken):
        data = {"name": "t", "surface": {"kind": "tiling", "pattern": "soccer", "depth": 2}, "thicken": thicken}
        return stage.params(load_recipe(None, data=data))["gap_mm_effective"]

    assert gap(thickness_mm=1.6) == pytest.approx(1.6 + 2 * 0.8 + 0.4)  # tilings are embossed on both faces
    assert gap(thickness_mm=1.6, emboss_sides="outer") == pytest.approx(1.6 + 0.8 + 0.4)
    assert gap(thickness_mm=1.6, emboss=False) == 2.4  # 1.6 + 0.4 fits in gap_mm
    assert gap(mode="lattice", strut_mm=3.0) == pytest.approx(3.4)
    plain = {"name": "d", "surface": {"kind": "disk", "radius": 1}, "thicken": {"thickness_mm": 1.6}}
    assert stage.params(load_recipe(None, data=plain))["gap_mm_effective"] == 2.4


class _Recorder(Progress):
    def __init__(self):
        self.lines = []

    def update(self, text, fraction=None):
        self.lines.append((text, fraction))


def test_run_returns_an_embedding_artifact_with_its_figures():
    mesh = generate(disk.Section(radius=1.2, edge_length=0.15))
    params = stage.params(_recipe(scale_mm=20.0))
    rec = _Recorder()
    art = stage.run(params, {"surface": mesh.to_artifact()}, rec)
    emb = Embedding.from_artifact(from_bytes(to_bytes(art)))
    assert emb.positions.shape == (mesh.n_vertices, 3)
    assert emb.residual.shape == (len(mesh.springs),)
    info = emb.info
    for key in ("residual_rms", "residual_max", "iterations", "stop_reason", "min_clearance_mm", "dihedral_p99_deg", "solver"):
        assert key in info, key
    # the run time is kept beside the artifact, out of its digest
    assert "seconds" not in info and art.timings["seconds"] > 0
    assert info["residual_rms"] <= 1e-3 and info["residual_max"] <= 2e-2 and info["stop_reason"] == "converged"
    # gap 2.4 mm at 20 mm per unit is 0.12 units; the clearance report is in mm at that scale
    assert info["gap"] == pytest.approx(max(0.12, np.median(mesh.rest[mesh.spring_kind == 0])))
    assert info["min_clearance_mm"] == pytest.approx(info["min_clearance"] * 20.0)
    assert any(t.startswith("iter ") for t, _ in rec.lines) or info["iterations"] < 5
    # deterministic: the same params give the same bytes
    again = stage.run(params, {"surface": mesh.to_artifact()}, Progress())
    assert np.array_equal(again.arrays["positions"], art.arrays["positions"])


def test_run_refuses_an_unusable_result():
    mesh = generate(disk.Section(radius=2.0, edge_length=0.15))
    params = stage.params(_recipe())
    params["max_iterations"] = 2
    with pytest.raises(StageFailed) as err:
        stage.run(params, {"surface": mesh.to_artifact()}, Progress())
    assert "embed." in err.value.hint


def test_settle_progress_says_how_far_the_energy_fell_over_the_window():
    from fabkit.embedding.driver import _report_fn

    rec, on = _Recorder(), {"settling": False}
    report = _report_fn(rec, 0.0, lambda: None if on["settling"] else 1.0, lambda: on["settling"], window=100, every_s=0.0)
    report(5, 2.0, 1e-3, 1e-2)
    assert rec.lines[-1][1] == 1.0 and not rec.lines[-1][0].startswith("settling")
    on["settling"] = True
    for i in range(1, 301):
        report(i, 1.0 + 1.0 / i, 1e-3, 1e-2)
    text, fraction = rec.lines[-1]
    # the fall over the last 100 iterations, from iteration 200 to 300: 1/200 - 1/300
    assert text.startswith("settling: iter 300") and fraction is None
    assert f", fell {1 / 200 - 1 / 300:.1e} in the last 100 " in text
    report(1, 5.0, 1e-3, 1e-2)  # a new relaxation starts its count again
    assert "fell" not in rec.lines[-1][0]


def test_an_unusable_embedding_with_a_pinned_boundary_names_the_pins():
    from fabkit.stages.embed import _unusable_hint

    assert _unusable_hint({"pins": ["boundary"]}).startswith("embed.pins: boundary holds a whole boundary")
    assert _unusable_hint({"pins": ["centre", 3]}).startswith("embed.time_limit_s")
