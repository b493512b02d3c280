"""PLY output of the embedded surface (``surface.ply``)."""

from __future__ import annotations

import numpy as np


def surface_ply_bytes(
    positions: np.ndarray,
    uv: np.ndarray,
    faces: np.ndarray,
    edges: np.ndarray | None = None,
    edge_residual: np.ndarray | None = None,
    comments: tuple[str, ...] = (),
) -> bytes:
    """Binary little-endian PLY of an embedded intrinsic mesh.

    Parameters
    ----------
    positions : (n, 3) float64, hyperbolic units
        The embedding; written as double properties ``x y z``.
    uv : (n, 2) float64
        Intrinsic coordinates in the model named by report.json's
        ``surface.model``; written as double properties ``u v``.
    faces : (m, 3) int
        Written as ``vertex_indices`` (uchar count, int indices).
    edges : (e, 2) int, optional
        Mesh edges, written as an ``edge`` element (``vertex1 vertex2``) ...
    edge_residual : (e,) float64, optional
        ... with the relative length error of each as double ``residual``.
    """
    positions = np.asarray(positions, dtype="<f8").reshape(-1, 3)
    uv = np.asarray(uv, dtype="<f8").reshape(-1, 2)
    faces = np.asarray(faces).reshape(-1, 3)
    n, m = len(positions), len(faces)
    head = ["ply", "format binary_little_endian 1.0", "comment written by fabkit"]
    head += [f"comment {c}" for c in comments]
    head += [f"element vertex {n}"] + [f"property double {p}" for p in "x y z u v".split()]
    head += [f"element face {m}", "property list uchar int vertex_indices"]
    if edges is not None:
        edges = np.asarray(edges).reshape(-1, 2)
        head += [f"element edge {len(edges)}", "property int vertex1", "property int vertex2"]
        if edge_residual is not None:
            head += ["property double residual"]
    head += ["end_header"]
    vert = np.empty(n, dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("u", "<f8"), ("v", "<f8")])
    vert["x"], vert["y"], vert["z"] = positions.T
    vert["u"], vert["v"] = uv.T
    face = np.empty(m, dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face["n"] = 3
    face["i"] = faces
    chunks = [("\n".join(head) + "\n").encode("ascii"), vert.tobytes(), face.tobytes()]
    if edges is not None:
        fields = [("a", "<i4"), ("b", "<i4")] + ([("r", "<f8")] if edge_residual is not None else [])
        edge = np.empty(len(edges), dtype=fields)
        edge["a"], edge["b"] = edges.T
        if edge_residual is not None:
            edge["r"] = edge_residual
        chunks.append(edge.tobytes())
    return b"".join(chunks)
