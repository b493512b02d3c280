"""Binary STL: the print file every slicer reads.

A binary STL is an 80-byte header, a little-endian uint32 triangle count and
one 50-byte record per triangle (normal, three vertices as float32, a uint16
attribute). :func:`stl_bytes` writes it deterministically: the header is fixed,
the normals are computed from the float32 geometry that is written, and the
triangles keep their order and winding (counter-clockwise seen from outside).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: The fixed 80-byte header. It must not start with ``solid`` (readers would
#: take the file for ASCII STL).
HEADER = b"fabkit binary STL, units mm".ljust(80, b" ")

_RECORD = np.dtype(
    [("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attr", "<u2")]
)
assert _RECORD.itemsize == 50


def _face_normals(tris: np.ndarray) -> np.ndarray:
    """Unit normals of triangles, (m, 3, 3) -> (m, 3); zero for degenerate ones."""
    t = tris.astype(np.float64)
    n = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def stl_bytes(vertices: np.ndarray, faces: np.ndarray) -> bytes:
    """Encode a triangle mesh as binary STL.

    Parameters
    ----------
    vertices : (n, 3) float, mm
    faces : (m, 3) int
        Vertex indices, counter-clockwise seen from outside (kept as given).

    Returns
    -------
    bytes
        ``84 + 50 m`` bytes; the same mesh always gives the same bytes.
    """
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ValueError(
            f"face indices must lie in [0, {len(vertices)}), got [{faces.min()}, {faces.max()}]"
        )
    tris = vertices.astype(np.float32)[faces]
    rec = np.zeros(len(faces), dtype=_RECORD)
    rec["vertices"] = tris
    rec["normal"] = _face_normals(tris).astype(np.float32)
    return HEADER + np.uint32(len(faces)).astype("<u4").tobytes() + rec.tobytes()


def write_stl(path: str | Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """Write :func:`stl_bytes` to ``path`` atomically."""
    from fabkit.artifact import atomic_write_bytes

    atomic_write_bytes(Path(path), stl_bytes(vertices, faces))


def parse_stl(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Decode a binary STL, welding vertices with identical float32 coordinates.

    Returns
    -------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64
    """
    if len(data) < 84:
        raise ValueError(f"binary STL needs at least 84 bytes, got {len(data)}")
    count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    if len(data) != 84 + 50 * count:
        raise ValueError(
            f"binary STL header says {count} triangles ({84 + 50 * count} bytes), file has {len(data)} bytes"
        )
    rec = np.frombuffer(data, dtype=_RECORD, count=count, offset=84)
    corners = np.ascontiguousarray(rec["vertices"]).reshape(-1, 3)
    unique, inverse = np.unique(corners, axis=0, return_inverse=True)
    return unique.astype(np.float64), inverse.reshape(-1, 3).astype(np.int64)


def parse_records(data: bytes, count: int | None = None) -> np.ndarray:
    """The first ``count`` triangles of a binary STL (default: as many as its header gives), as written: (m, 3, 3) float64, mm."""
    if count is None:
        count = int(np.frombuffer(data, dtype="<u4", count=1, offset=80)[0])
    rec = np.frombuffer(data, dtype=_RECORD, count=count, offset=84)
    return rec["vertices"].astype(np.float64)


def read_stl(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a binary STL file; see :func:`parse_stl`. ASCII STL goes through trimesh."""
    data = Path(path).read_bytes()
    if data[:5] == b"solid" and len(data) != 84 + 50 * int.from_bytes(data[80:84], "little"):
        import trimesh

        mesh = trimesh.load_mesh(str(path), file_type="stl", process=True)
        return np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)
    return parse_stl(data)
