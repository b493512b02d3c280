"""The support stage on random scenes: whatever the pieces, one manifold body on z = 0."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from fabkit.constants import TOL
from fabkit.errors import StageFailed
from fabkit.fab.support.stand import StandOptions, stand
from fabkit.meshops.repair import float32_collisions, is_manifold, needle_faces
from fabkit.mesh import Solid

piece = st.tuples(
    st.sampled_from(["cube", "sphere", "cylinder"]),
    st.tuples(*[st.floats(-15, 15, allow_nan=False)] * 2, st.floats(0, 20, allow_nan=False)),  # position, mm
    st.floats(2, 8, allow_nan=False),  # size, mm
    st.tuples(*[st.floats(0, 90, allow_nan=False)] * 3),  # rotation, degrees
)


def _volume(solid: Solid) -> float:
    V, F = solid.vertices, solid.faces
    return float(np.einsum("ij,ij->i", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])).sum() / 6)


def _scene(pieces):
    from fabkit.meshops import manifold as m3

    parts = []
    for kind, pos, size, rot in pieces:
        if kind == "cube":
            p = m3.cube((size, size, 0.6 * size), center=True)
        elif kind == "sphere":
            p = m3.sphere(0.5 * size, 24)
        else:
            p = m3.cylinder(size, 0.3 * size, 0.3 * size, 20, center=True)
        parts.append(p.rotate(rot).translate(pos))
    return Solid(*m3.to_arrays(m3.union(parts), precision="float32"))


@pytest.mark.slow  # forty random scenes through the support stage, about 10 s
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(piece, min_size=1, max_size=4), st.sampled_from(["plate", "rim", "pedestal"]))
def test_any_scene_becomes_one_clean_body(pieces, base):
    """Floating pieces are held by struts, resting ones by the base: one clean body, or a clear refusal."""
    solid = _scene(pieces)
    # Pieces that only touch along an edge or at a corner leave coincident vertices
    # (a non-manifold STL); no thickened wall is like that, and the stage's input never is.
    assume(len(float32_collisions(solid.vertices)) == 0)
    try:
        s = stand(solid, StandOptions(base=base, supports="auto", orient="auto"))
    except StageFailed as exc:
        # A plate joins everything; a rim or a pedestal joins only what stands
        # on it, and pieces held from the bed beside it stay apart: refused.
        assert base != "plate" and "separate bodies" in str(exc), exc
        event(f"refused on a {base}")
        return
    event(f"one body on a {base}")
    assert is_manifold(s.vertices, s.faces)
    assert s.vertices[:, 2].min() == 0.0
    assert len(float32_collisions(s.vertices)) == 0
    assert len(needle_faces(s.vertices, s.faces, TOL.weld_mm)) == 0
    from fabkit.meshops import manifold as m3

    man = m3.from_arrays(s.vertices, s.faces, precision="float32")
    assert len(m3.shells(man)) == 1
    # the union only adds: the print holds at least the model, less what sank into the base
    sunk = s.info["base"].get("overlap_mm", 0.0) * s.info["base"].get("area_mm2", 0.0)
    assert man.volume() >= _volume(solid) - sunk - 1e-6
