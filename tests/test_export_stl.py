"""Binary STL: bytes, round trips, and what PrusaSlicer and admesh say of it."""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest

from fabkit.io.stl import HEADER, parse_stl, read_stl, stl_bytes


def _mesh(man):
    from fabkit.meshops import manifold as m3

    return m3.to_arrays(man, precision="float32")


@pytest.fixture
def cube_and_sphere():
    from fabkit.meshops import manifold as m3

    return m3.cube((10, 10, 10)) + m3.sphere(4, 24).translate((10, 10, 10))


def test_tetrahedron_bytes_match_the_format():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    data = stl_bytes(V, F)
    assert len(data) == 84 + 50 * 4
    assert data[:80] == HEADER and not data.startswith(b"solid")
    assert int.from_bytes(data[80:84], "little") == 4
    rec = np.frombuffer(data[84:], dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    np.testing.assert_array_equal(rec["v"], V[F].astype(np.float32))
    # outward unit normals: first face (z = 0) points down, last one along (1,1,1)/sqrt 3
    np.testing.assert_allclose(rec["n"][0], [0, 0, -1], atol=1e-7)
    np.testing.assert_allclose(rec["n"][3], np.ones(3) / np.sqrt(3), rtol=1e-6)
    assert (rec["a"] == 0).all()


def test_bytes_are_deterministic_and_round_trip(cube_and_sphere):
    V, F = _mesh(cube_and_sphere)
    a, b = stl_bytes(V, F), stl_bytes(V.copy(), F.copy())
    assert a == b
    V2, F2 = parse_stl(a)
    assert len(F2) == len(F) and len(V2) == len(V)
    np.testing.assert_allclose(np.sort(V2, axis=0), np.sort(V.astype(np.float32).astype(float), axis=0))


def test_trimesh_reads_the_same_volume(cube_and_sphere, tmp_path):
    import trimesh

    V, F = _mesh(cube_and_sphere)
    path = tmp_path / "m.stl"
    path.write_bytes(stl_bytes(V, F))
    mesh = trimesh.load_mesh(path, process=True)
    assert mesh.is_volume and mesh.is_winding_consistent
    np.testing.assert_allclose(mesh.volume, cube_and_sphere.volume(), rtol=1e-5)
    V2, F2 = read_stl(path)
    assert len(F2) == len(F)


def test_degenerate_face_gets_a_zero_normal():
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], float)
    data = stl_bytes(V, [[0, 1, 2]])
    n = np.frombuffer(data, "<f4", count=3, offset=84)
    np.testing.assert_array_equal(n, 0)


def test_bad_indices_are_refused():
    with pytest.raises(ValueError, match=r"\[0, 3\)"):
        stl_bytes(np.zeros((3, 3)), [[0, 1, 3]])


def prusa_info(path) -> dict:
    out = subprocess.run(["prusa-slicer", "--info", str(path)], capture_output=True, encoding="utf-8", errors="replace", timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return dict(re.findall(r"^(\w+) = +(.*)$", out.stdout, flags=re.M))


def admesh_stats(path) -> dict:
    out = subprocess.run(["admesh", str(path)], capture_output=True, encoding="utf-8", errors="replace", timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return {k.strip(): int(v) for k, v in re.findall(r"^([A-Za-z][A-Za-z ]*?)\s*:\s+(\d+)(?:\s|$)", out.stdout, flags=re.M)}


@pytest.mark.skipif(shutil.which("prusa-slicer") is None, reason="prusa-slicer not installed")
def test_prusaslicer_sees_one_manifold_part(cube_and_sphere, tmp_path):
    V, F = _mesh(cube_and_sphere)
    path = tmp_path / "m.stl"
    path.write_bytes(stl_bytes(V, F))
    info = prusa_info(path)
    assert info["manifold"] == "yes"
    assert int(info["number_of_parts"]) == 1
    np.testing.assert_allclose(float(info["volume"]), cube_and_sphere.volume(), rtol=1e-4)


@pytest.mark.skipif(shutil.which("admesh") is None, reason="admesh not installed")
def test_admesh_fixes_nothing(cube_and_sphere, tmp_path):
    V, F = _mesh(cube_and_sphere)
    path = tmp_path / "m.stl"
    path.write_bytes(stl_bytes(V, F))
    stats = admesh_stats(path)
    assert stats["Edges fixed"] == 0
    assert stats["Facets reversed"] == 0
    assert stats["Backwards edges"] == 0
    assert stats["Normals fixed"] == 0
    assert stats["Number of parts"] == 1


@pytest.mark.skipif(shutil.which("admesh") is None, reason="admesh not installed")
def test_admesh_notices_a_flipped_face(cube_and_sphere, tmp_path):
    """The admesh check can fail: one reversed triangle is reported."""
    V, F = _mesh(cube_and_sphere)
    F = F.copy()
    F[0] = F[0, ::-1]
    path = tmp_path / "bad.stl"
    path.write_bytes(stl_bytes(V, F))
    stats = admesh_stats(path)
    assert stats["Facets reversed"] + stats["Backwards edges"] > 0
