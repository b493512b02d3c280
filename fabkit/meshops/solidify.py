"""Between numpy triangle meshes and manifold3d, with welding.

manifold3d decides manifoldness by shared vertex indices and works in
float32: weld first, scale to millimetres before converting. Use these from
any stage that builds solids (thicken, simplify, support).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np



def to_manifold(vertices: np.ndarray, faces: np.ndarray):
    """A ``manifold3d.Manifold`` of a welded mesh in mm, in float32 as an STL keeps it.

    Parameters
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64, outward

    Raises
    ------
    fabkit.meshops.manifold.NotASolid
        manifold3d does not accept the mesh (its ``status`` names why).
    """
    from fabkit.meshops import manifold as m3

    return m3.from_arrays(vertices, faces, precision="float32")


def from_manifold(manifold):
    """(vertices (n, 3) float64, faces (m, 3) int64) of a Manifold, vertices shared as manifold3d keeps them."""
    from fabkit.meshops import manifold as m3

    return m3.to_arrays(manifold, precision="float32")


@dataclass
class SolidReport:
    """What manifold3d and the self-intersection test say of a closed mesh."""

    status: str  #: manifold3d's status name, "NoError" when it accepts the mesh
    bodies: int  #: connected pieces
    genus: int
    volume_mm3: float
    area_mm2: float
    self_intersecting_pairs: int  #: -1 when not computed

    @property
    def ok(self) -> bool:
        return self.status == "NoError" and self.bodies == 1 and self.self_intersecting_pairs in (0, -1) and self.volume_mm3 > 0


def inspect_solid(vertices: np.ndarray, faces: np.ndarray, *, self_intersections: bool = True) -> SolidReport:
    """Check a closed mesh with manifold3d (status, bodies, genus, volume) and :mod:`fabkit.meshops.intersect`.

    Parameters
    ----------
    vertices : (n, 3) float64, mm
    faces : (m, 3) int64
    self_intersections : bool
        Also count self-intersecting face pairs (the costly part).
    """
    from fabkit.meshops.intersect import intersecting_pairs
    from fabkit.meshops import manifold as m3

    m, status = m3.try_from_arrays(vertices, faces, precision="float32")
    if status != m3.OK:
        return SolidReport(status, 0, 0, 0.0, 0.0, -1)
    bodies = len(m3.shells(m))
    pairs = len(intersecting_pairs(vertices, faces)) if self_intersections else -1
    return SolidReport(status, bodies, int(m.genus()), float(m.volume()), float(m.surface_area()), pairs)


def solid_problems(vertices: np.ndarray, faces: np.ndarray, status: str, genus: int, genus_why: str) -> list[str]:
    """What keeps a union from being one clean body: manifold3d's status, bodies, genus, crossing faces.

    ``status`` is the union's manifold3d status name; ``genus`` the genus the
    body should have and ``genus_why`` what a wrong one means. Empty when fine.
    """
    from fabkit.meshops.intersect import intersecting_pairs

    if status != "NoError":
        return [f"manifold3d status {status}"]
    problems = []
    report = inspect_solid(vertices, faces, self_intersections=False)
    if report.bodies != 1:
        problems.append(f"{report.bodies} bodies, expected 1")
    if report.genus != genus:
        problems.append(f"genus {report.genus}, expected {genus}{genus_why}")
    pairs, points = intersecting_pairs(vertices, faces, return_points=True)
    if len(pairs):
        x, y, z = points[0]
        problems.append(f"{len(pairs)} self-intersecting face pairs, the first at ({x:.1f}, {y:.1f}, {z:.1f}) mm")
    return problems


def mesh_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume of a closed mesh, mm^3 (positive when outward), in float64."""
    T = np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)]
    return float(np.einsum("ij,ij->i", T[:, 0], np.cross(T[:, 1], T[:, 2])).sum() / 6.0)


def mesh_area(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Total area of a triangle mesh, in the square of the vertices' unit."""
    T = np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)]
    return float(0.5 * np.linalg.norm(np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]), axis=1).sum())
