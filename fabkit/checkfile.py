"""``fabkit check FILE``: the printability report for any mesh file a user brings.

:func:`check_file` loads an STL, 3MF, OBJ or PLY file (trimesh, vertices
welded), runs the validate stage's checks against a printer profile and
returns the report. The command line maps it to an exit code with
:func:`exit_code`: 0 when every check passes (warnings allowed), 1 when one
fails; unusable input raises :class:`~fabkit.errors.InputError` (exit 2).
"""

from __future__ import annotations

import stat
from pathlib import Path
from typing import Any

import numpy as np

from fabkit.errors import InputError

#: Extensions trimesh reads as meshes here.
MESH_SUFFIXES = (".stl", ".3mf", ".obj", ".ply", ".off", ".glb", ".gltf")


#: Coordinates beyond this (mm, 1000 km) are refused: welding on a 1e-8 grid in int64 (trimesh) and
#: manifold3d's slicing (Clipper2, "Values exceed permitted range") stop being exact past about 1e10.
COORD_LIMIT_MM = 1e9


def load_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a mesh file into welded vertices and faces.

    Returns
    -------
    vertices : (n, 3) float64, the file's unit (mm for STL by convention)
    faces : (m, 3) int64

    Raises
    ------
    InputError
        Missing, unreadable or not a regular file (a FIFO would block the
        read), not a mesh, no triangles, a binary STL shorter than its header
        says, a triangle with NaN or infinite coordinates (named), or
        coordinates past :data:`COORD_LIMIT_MM`.
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise InputError(f"{p}: no such file") from None
    except OSError as exc:
        raise InputError(f"{p}: unreadable ({exc.strerror})") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{p}: is a folder, not a mesh file")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"{p}: not a regular file (a FIFO, socket or device), not a mesh file")
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise InputError(f"{p}: not a mesh (expected one of {', '.join(MESH_SUFFIXES)}, got {suffix or 'no extension'})")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"{p}: unreadable ({exc.strerror})") from None
    if not data:
        raise InputError(f"{p}: not a mesh (the file is empty)")
    if suffix == ".stl":
        _check_binary_stl(p, data)
    import trimesh

    try:
        with np.errstate(all="ignore"):
            mesh = trimesh.load(str(p), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds on bad input
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{p}: not a mesh that can be read ({first})") from None
    faces = getattr(mesh, "faces", None)
    vertices = getattr(mesh, "vertices", None)
    if faces is None or vertices is None or len(faces) == 0:
        raise InputError(f"{p}: not a mesh (no triangles in the file)")
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    _check_coordinates(p, vertices[faces])
    welded = trimesh.Trimesh(vertices, faces, process=True)
    return np.asarray(welded.vertices, dtype=np.float64), np.asarray(welded.faces, dtype=np.int64)


def _check_binary_stl(p: Path, data: bytes) -> None:
    """Refuse a binary STL with fewer triangles than its header promises, or unusable coordinates, by name."""
    if len(data) < 84:
        if not data.lstrip().lower().startswith(b"solid"):
            raise InputError(f"{p}: not a mesh (binary STL needs at least 84 bytes, the file has {len(data)})")
        return
    count = int.from_bytes(data[80:84], "little")
    expected = 84 + 50 * count
    if len(data) == expected:
        from fabkit.io.stl import parse_records

        _check_coordinates(p, parse_records(data))
        return
    if _looks_like_text(data):
        return  # ASCII STL: trimesh reads it, and the coordinates are checked after
    if len(data) < expected:
        whole = (len(data) - 84) // 50
        raise InputError(
            f"{p}: binary STL truncated: its header promises {count:,} triangles ({expected:,} bytes), "
            f"the file holds {len(data):,} bytes, {whole:,} whole triangles"
        )


def _looks_like_text(data: bytes) -> bool:
    head = data[:2048]
    return head.lstrip().lower().startswith(b"solid") and all(32 <= b < 127 or b in (9, 10, 13) for b in head)


def _check_coordinates(p: Path, triangles: np.ndarray) -> None:
    """``triangles`` (m, 3, 3): refuse the first with a NaN or infinite coordinate, then any past the limit."""
    bad = ~np.isfinite(triangles).all(axis=(1, 2))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        corner = next(c for c in triangles[i] if not np.isfinite(c).all())
        raise InputError(
            f"{p}: not a mesh that can be used: triangle {i} has NaN or infinite coordinates "
            f"({', '.join(f'{float(x):g}' for x in corner)}) (triangles with them: {int(bad.sum()):,} of {len(triangles):,})"
        )
    largest = float(np.abs(triangles).max()) if len(triangles) else 0.0
    if largest > COORD_LIMIT_MM:
        i = int(np.flatnonzero((np.abs(triangles) > COORD_LIMIT_MM).any(axis=(1, 2)))[0])
        raise InputError(
            f"{p}: not a mesh that can be used: coordinates reach {largest:.3g} (first in triangle {i}), past "
            f"{COORD_LIMIT_MM:.0e} mm (1000 km), where the mesh tools stop being exact; is the file in mm?"
        )


def check_file(
    path: str | Path,
    *,
    printer: dict | None = None,
    profile: str = "fdm",
    material: str | None = None,
    slicer: str = "none",
    renders: bool = False,
) -> dict[str, Any]:
    """The printability report of a mesh file.

    Parameters
    ----------
    path : str or Path
        STL, 3MF, OBJ or PLY, in mm.
    printer : dict, optional
        Overrides of the profile (``bed_mm``, ``nozzle_mm``, ``layer_mm``,
        ``min_wall_mm``, ``overhang_deg``).
    profile : {"fdm", "resin"}
    material : str, optional
        A key of :data:`fabkit.constants.MATERIALS`; default PLA for ``fdm``, resin for ``resin``.
    slicer : {"none", "prusaslicer"}
        Also slice with PrusaSlicer and report its time and filament.
    renders : bool
        Also render the print from three sides; the PNGs are returned under
        ``"images"`` (name -> bytes; not JSON: pop it before writing report.json).

    Returns
    -------
    dict
        ``file``, ``mesh`` (vertex and face counts, bounds in mm), ``checks``
        (list of check entries), ``ok`` (no check fails), ``printer`` (the
        resolved limits), ``material``, and ``images`` when ``renders``.

    Raises
    ------
    InputError
        The file is not a usable mesh.
    RecipeError
        Unknown profile, material or printer key.
    """
    from fabkit.report.checks import run_checks
    from fabkit.report.limits import resolve_material, resolve_printer
    from fabkit.report.meshdata import PrintMesh

    limits = resolve_printer(profile, printer, source="--set")
    mat = resolve_material(material, source="--material", profile=profile)
    from fabkit.meshops.manifold import NotASolid

    vertices, faces = load_mesh(path)
    pm = PrintMesh(vertices, faces, name=Path(path).name)
    try:
        run = run_checks(pm, limits, mat, slicer=slicer)
    except NotASolid as exc:  # the checks build the solid from the file: manifold3d refused it
        raise InputError(f"{path}: not a mesh that can be used: manifold3d refuses it ({exc.status})") from None
    report: dict[str, Any] = {
        "file": str(path),
        "mesh": {"vertices": int(len(vertices)), "faces": int(len(faces)), "bounds_mm": pm.bounds.tolist()},
        "checks": run.checks,
        "ok": run.ok,
        "printer": limits,
        "material": mat,
    }
    if renders:
        from fabkit.report.render import render_print_views

        report["images"] = render_print_views(pm, run.marks, limits)
    return report


def exit_code(report: dict) -> int:
    """0 when no check fails (warnings allowed), 1 otherwise."""
    return 0 if report.get("ok") else 1
