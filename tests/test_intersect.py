"""Self-intersection test: closed cases and a brute-force reference."""

from __future__ import annotations

import numpy as np
import pytest

from fabkit.meshops.intersect import intersecting_faces, intersecting_pairs, pairs_between


def _two(t1, t2):
    V = np.array(list(t1) + list(t2), dtype=float)
    return V, np.array([[0, 1, 2], [3, 4, 5]])


def test_crossing_triangles():
    V, F = _two([(0, 0, 0), (2, 0, 0), (0, 2, 0)], [(0.5, 0.5, -1), (0.5, 0.5, 1), (3, 3, 0.2)])
    pairs, pts = intersecting_pairs(V, F, return_points=True)
    np.testing.assert_array_equal(pairs, [[0, 1]])
    # The crossing segment lies in z = 0 inside the first triangle.
    assert abs(pts[0, 2]) < 1e-12
    assert pts[0, 0] >= 0 and pts[0, 1] >= 0 and pts[0, 0] + pts[0, 1] <= 2


def test_separate_triangles():
    V, F = _two([(0, 0, 0), (2, 0, 0), (0, 2, 0)], [(0.5, 0.5, 0.1), (0.5, 0.5, 1), (3, 3, 0.2)])
    assert len(intersecting_pairs(V, F)) == 0


def test_touching_point_counts():
    # A corner of the second triangle touches the interior of the first.
    V, F = _two([(0, 0, 0), (2, 0, 0), (0, 2, 0)], [(0.5, 0.5, 0.0), (0.5, 0.5, 1), (1, 2, 1)])
    assert len(intersecting_pairs(V, F)) == 1


def test_coplanar_overlap_and_disjoint():
    V, F = _two([(0, 0, 0), (2, 0, 0), (0, 2, 0)], [(0.5, 0.5, 0), (3, 0.5, 0), (0.5, 3, 0)])
    assert len(intersecting_pairs(V, F)) == 1
    V, F = _two([(0, 0, 0), (2, 0, 0), (0, 2, 0)], [(1.1, 1.1, 0), (3, 1.1, 0), (1.1, 3, 0)])
    assert len(intersecting_pairs(V, F)) == 0


def test_shared_vertex_crossing_and_fan():
    # Two faces sharing vertex 0 whose interiors cross each other.
    V = np.array([(0, 0, 0), (2, 0, 0), (0, 2, 0), (1, 1, -1), (1, 1, 1)], float)
    F = np.array([[0, 1, 2], [0, 3, 4]])
    assert len(intersecting_pairs(V, F)) == 1
    # A proper fan around vertex 0: neighbours only.
    ang = np.linspace(0, 2 * np.pi, 7)[:-1]
    V = np.r_[[[0, 0, 0]], np.c_[np.cos(ang), np.sin(ang), 0.3 * np.cos(3 * ang)]]
    F = np.array([[0, 1 + i, 1 + (i + 1) % 6] for i in range(6)])
    assert len(intersecting_pairs(V, F)) == 0


def test_shared_edge_folded_flat():
    # Two coplanar faces on the same side of their shared edge overlap.
    V = np.array([(0, 0, 0), (2, 0, 0), (1, 1, 0), (1, 2, 0)], float)
    assert len(intersecting_pairs(V, np.array([[0, 1, 2], [1, 0, 3]]))) == 1
    V[3] = (1, -1, 0)
    assert len(intersecting_pairs(V, np.array([[0, 1, 2], [1, 0, 3]]))) == 0


def _grid(n, z=None):
    x, y = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    zz = np.zeros_like(x) if z is None else z(x, y)
    V = np.c_[x.ravel(), y.ravel(), zz.ravel()]
    idx = np.arange(n * n).reshape(n, n)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    return V, np.r_[np.c_[a, b, d], np.c_[a, d, c]]


def test_clean_surfaces_have_none():
    trimesh = pytest.importorskip("trimesh")
    s = trimesh.creation.icosphere(subdivisions=4)
    assert len(intersecting_pairs(s.vertices, s.faces)) == 0
    V, F = _grid(40, lambda x, y: 0.05 * np.sin(20 * x) * np.cos(15 * y))
    assert len(intersecting_pairs(V, F)) == 0
    V, F = _grid(30)  # exactly flat: all pairs coplanar
    assert len(intersecting_pairs(V, F)) == 0


def test_planted_crossing_in_grid():
    V, F = _grid(30, lambda x, y: 0.02 * np.sin(6 * x))
    # A vertical triangle piercing the sheet near (0.5, 0.5), far from the rim.
    spike = np.array([(0.5, 0.5, -0.2), (0.52, 0.51, 0.2), (0.49, 0.53, 0.2)])
    V2 = np.r_[V, spike]
    F2 = np.r_[F, [[len(V), len(V) + 1, len(V) + 2]]]
    pairs = intersecting_pairs(V2, F2)
    assert len(pairs) >= 1
    assert np.all(pairs[:, 1] == len(F))  # every hit involves the spike
    faces = intersecting_faces(V2, F2)
    assert len(F) in faces
    # The sheet faces hit are those whose xy-footprint the spike crosses: near the centre.
    centres = V[F[faces[faces < len(F)]]].mean(axis=1)
    assert np.all(np.abs(centres[:, :2] - 0.5) < 0.1)
    between = pairs_between(V, F, spike, [[0, 1, 2]])
    np.testing.assert_array_equal(np.sort(between[:, 0]), np.sort(pairs[:, 0]))


def test_pushed_vertex_through_sphere():
    trimesh = pytest.importorskip("trimesh")
    s = trimesh.creation.icosphere(subdivisions=2)
    V = np.array(s.vertices)
    top = int(np.argmax(V[:, 2]))
    V[top] = (0, 0, -1.3)  # through the bottom of the sphere
    faces = intersecting_faces(V, s.faces)
    assert len(faces) > 0
    assert np.any(np.isin(s.faces[faces], top).any(axis=1))


@pytest.mark.parametrize("seed", [0, 1])
def test_pairs_involving_marked_faces_are_the_full_answer_restricted(seed):
    rng = np.random.default_rng(seed)
    n = 80
    T = rng.uniform(0, 1, (n, 1, 3)) + rng.normal(0, 0.12, (n, 3, 3))
    V, F = T.reshape(-1, 3), np.arange(3 * n).reshape(n, 3)
    full = intersecting_pairs(V, F)
    mark = rng.random(n) < 0.2
    got = intersecting_pairs(V, F, involving=mark)
    expected = full[mark[full[:, 0]] | mark[full[:, 1]]]
    assert len(expected) > 0 and len(expected) < len(full)
    np.testing.assert_array_equal(got, expected)


def _segment_hits_triangle(p, q, tri):
    """Reference: does segment pq cross triangle tri (Moller-Trumbore)?"""
    d = q - p
    e1, e2 = tri[1] - tri[0], tri[2] - tri[0]
    h = np.cross(d, e2)
    a = e1 @ h
    if abs(a) < 1e-14:
        return False
    f = 1.0 / a
    s = p - tri[0]
    u = f * (s @ h)
    if u < 0 or u > 1:
        return False
    qq = np.cross(s, e1)
    v = f * (d @ qq)
    if v < 0 or u + v > 1:
        return False
    t = f * (e2 @ qq)
    return 0 <= t <= 1


def _reference(T1, T2):
    for A, B in ((T1, T2), (T2, T1)):
        for i in range(3):
            if _segment_hits_triangle(A[i], A[(i + 1) % 3], B):
                return True
    return False


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_triangles_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = 60
    centres = rng.uniform(0, 1, (n, 3))
    T = centres[:, None, :] + rng.normal(0, 0.12, (n, 3, 3))
    V = T.reshape(-1, 3)
    F = np.arange(3 * n).reshape(n, 3)
    expected = {(i, j) for i in range(n) for j in range(i + 1, n) if _reference(T[i], T[j])}
    got = {tuple(p) for p in intersecting_pairs(V, F).tolist()}
    assert got == expected
    assert len(expected) > 0


def test_nearly_coplanar_disjoint_faces_far_from_origin():
    """Two faces of a gently curved sheet, 0.05 apart, in a large frame: no crossing.

    Their planes differ by about 1e-9: a zero tolerance scaled to the whole
    mesh once called some corners 'in the other plane' and found a false hit.
    """
    z = lambda x, y: -4.8 + 7e-4 * x + 1e-6 * x * x  # noqa: E731
    A = [(0.5006, 0.4), (0.5006, 0.0), (0.4506, 0.0)]
    B = [(0.4506, 0.8), (0.5006, 0.8), (0.4506, 0.4)]
    V = np.array([(x, y, z(x, y)) for x, y in A + B] + [(12.0, 4.0, 5.0)])
    F = np.array([[0, 1, 2], [3, 4, 5], [6, 6, 6]])
    assert len(intersecting_pairs(V, F[:2])) == 0
    # The far vertex only widens the frame (its face has zero area and takes no part).
    assert len(intersecting_pairs(V, F)) == 0


def _brute_box_pairs(lo, hi):
    ov = np.all(lo[:, None] <= hi[None], axis=2) & np.all(lo[None] <= hi[:, None], axis=2)
    i, j = np.nonzero(np.triu(ov, 1))
    return set(zip(i.tolist(), j.tolist()))


@pytest.mark.parametrize("seed", range(6))
def test_box_pairs_match_brute_force(seed):
    from fabkit.meshops.intersect import box_pairs

    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 300))
    lo = rng.uniform(0, 1, (n, 3))
    if seed % 2:
        lo = np.round(lo * 4) / 4  # many equal corners: touching boxes count
    ext = rng.exponential(0.03, (n, 3))
    ext[rng.uniform(size=n) < 0.1] *= 30  # some boxes far larger than the rest
    if seed % 3 == 0:
        ext[:, 2] = 0.0  # flat boxes, as of faces in one plane
    hi = lo + ext
    got = box_pairs(lo, hi)
    assert len(got) == len({tuple(p) for p in got.tolist()})  # each pair once
    assert np.all(got[:, 0] < got[:, 1])
    assert {tuple(p) for p in got.tolist()} == _brute_box_pairs(lo, hi)


def test_box_pairs_small_and_nan():
    from fabkit.meshops.intersect import box_pairs

    assert box_pairs(np.zeros((0, 3)), np.zeros((0, 3))).shape == (0, 2)
    assert box_pairs(np.zeros((1, 3)), np.ones((1, 3))).shape == (0, 2)
    lo = np.array([[0, 0, 0], [0.5, 0.5, 0.5], [np.nan, 0, 0], [0.9, 0.9, 0.9]], float)
    hi = lo + 0.5
    np.testing.assert_array_equal(box_pairs(lo, hi), [[0, 1], [1, 3]])  # a NaN box meets nothing, breaks nothing


def _sliver_plate(k=200, radius=40.0, height=2.0):
    """A closed disk plate whose top and bottom are zig-zag strips of long thin triangles."""
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    ring = np.c_[radius * np.cos(a), radius * np.sin(a)]
    V = np.r_[np.c_[ring, np.zeros(k)], np.c_[ring, np.full(k, height)]]
    zz, lo, hi = [0], 1, k - 1
    while lo <= hi:
        zz.append(lo)
        lo += 1
        if lo <= hi:
            zz.append(hi)
            hi -= 1
    F = []
    for i in range(len(zz) - 2):
        t = (zz[i], zz[i + 1], zz[i + 2]) if i % 2 == 0 else (zz[i + 1], zz[i], zz[i + 2])
        F += [t[::-1], tuple(x + k for x in t)]
    for i in range(k):
        j = (i + 1) % k
        F += [(i, j, j + k), (i, j + k, i + k)]
    return V, np.array(F, np.int64)


@pytest.mark.slow  # about 5 s
def test_long_thin_faces_beside_a_fine_sheet():
    # A plate of long slivers under a fine sheet, and a spike through both:
    # the broad phase must give exactly the overlapping boxes (it used to
    # pair every sliver with every face within its bounding sphere), and the
    # crossings found must be the spike's, as the brute-force test says.
    Vp, Fp = _sliver_plate()
    Vs, Fs = _grid(60, lambda x, y: 3.0 + 0.5 * np.sin(6 * x) * np.cos(5 * y))
    Vs = Vs * [60, 60, 1] - [30, 30, 0]
    spike = np.array([(0.3, 0.2, -1.0), (0.9, 0.4, 4.5), (0.1, 1.1, 4.5)])
    V = np.r_[Vp, Vs, spike]
    F = np.r_[Fp, Fs + len(Vp), [[len(Vp) + len(Vs), len(Vp) + len(Vs) + 1, len(Vp) + len(Vs) + 2]]]
    T = V[F]
    from fabkit.meshops.intersect import candidate_pairs

    got = {tuple(p) for p in candidate_pairs(V, F).tolist()}
    assert got == _brute_box_pairs(T.min(axis=1), T.max(axis=1))
    s = len(F) - 1
    expected = {(i, s) for i in range(s) if _reference(T[i], T[s])}
    pairs = {tuple(p) for p in intersecting_pairs(V, F).tolist()}
    assert pairs == expected
    assert any(i < len(Fp) for i, _ in expected) and any(i >= len(Fp) for i, _ in expected)
