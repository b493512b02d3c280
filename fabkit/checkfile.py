"""``fabkit check FILE``: the printability report for any mesh file a user brings.

:func:`check_file` loads an STL, 3MF, OBJ or PLY file (trimesh, vertices
welded), runs the validate stage's checks against a printer profile and
returns the report. The command line maps it to an exit code with
:func:`exit_code`: 0 when every check passes (warnings allowed), 1 when one
fails; unusable input raises :class:`~fabkit.errors.InputError` (exit 2).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from fabkit.errors import InputError

#: Extensions trimesh reads as meshes here.
MESH_SUFFIXES = (".stl", ".3mf", ".obj", ".ply", ".off", ".glb", ".gltf")


def load_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a mesh file into welded vertices and faces.

    Returns
    -------
    vertices : (n, 3) float64, the file's unit (mm for STL by convention)
    faces : (m, 3) int64

    Raises
    ------
    InputError
        Missing or unreadable file, not a mesh, or no triangles.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file")
    if p.is_dir():
        raise InputError(f"{p}: is a folder, not a mesh file")
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise InputError(f"{p}: not a mesh (expected one of {', '.join(MESH_SUFFIXES)}, got {suffix or 'no extension'})")
    try:
        size = p.stat().st_size
        with open(p, "rb"):
            pass
    except OSError as exc:
        raise InputError(f"{p}: unreadable ({exc.strerror})") from None
    if size == 0:
        raise InputError(f"{p}: not a mesh (the file is empty)")
    import trimesh

    try:
        mesh = trimesh.load(str(p), force="mesh", process=True)
    except Exception as exc:  # trimesh raises many kinds on bad input
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{p}: not a mesh that can be read ({first})") from None
    faces = getattr(mesh, "faces", None)
    vertices = getattr(mesh, "vertices", None)
    if faces is None or vertices is None or len(faces) == 0:
        raise InputError(f"{p}: not a mesh (no triangles in the file)")
    vertices = np.asarray(vertices, dtype=np.float64)
    if not np.all(np.isfinite(vertices)):
        raise InputError(f"{p}: not a mesh that can be used (vertices with NaN or infinite coordinates)")
    return vertices, np.asarray(faces, dtype=np.int64)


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

    limits = resolve_printer(profile, printer, source="--printer")
    mat = resolve_material(material, source="--material", profile=profile)
    vertices, faces = load_mesh(path)
    pm = PrintMesh(vertices, faces, name=Path(path).name)
    run = run_checks(pm, limits, mat, slicer=slicer)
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
