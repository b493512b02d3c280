"""``fabkit check FILE``: the printability report for any mesh file a user brings.

:func:`check_file` loads an STL, 3MF, OBJ or PLY file (trimesh, vertices
welded), runs the validate stage's checks against a printer profile and
returns the report. The command line maps it to an exit code with
:func:`exit_code`: 0 when every check passes (warnings allowed), 1 when one
fails; unusable input raises :class:`~fabkit.errors.InputError` (exit 2).
"""

from __future__ import annotations

import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fabkit.errors import InputError

#: Extensions trimesh reads as meshes here.
MESH_SUFFIXES = (".stl", ".3mf", ".obj", ".ply", ".off", ".glb", ".gltf")


#: Coordinates beyond this (mm, 1000 km) are refused: welding on a 1e-8 grid in int64 (trimesh) and
#: manifold3d's slicing (Clipper2, "Values exceed permitted range") stop being exact past about 1e10.
COORD_LIMIT_MM = 1e9


@dataclass
class MeshFile:
    """A mesh file as read: welded vertices and faces, and what was assumed to read it.

    Attributes
    ----------
    vertices : (n, 3) float64, mm (STL, OBJ, PLY carry no unit: read as mm; a 3MF's unit is converted)
    faces : (m, 3) int64
    notes : list of str
        Shown beside the report (a binary STL header's count of 0 read past,
        a 3MF's unit converted to mm).
    """

    vertices: np.ndarray
    faces: np.ndarray
    notes: list[str] = field(default_factory=list)


def load_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a mesh file into welded vertices and faces; see :func:`read_mesh_file`.

    Returns
    -------
    vertices : (n, 3) float64, mm (a 3MF's unit converted; STL, OBJ and PLY are read as mm)
    faces : (m, 3) int64
    """
    mesh = read_mesh_file(path)
    return mesh.vertices, mesh.faces


def read_mesh_file(path: str | Path) -> MeshFile:
    """Read a mesh file, welding its vertices.

    Raises
    ------
    InputError
        Missing, unreadable or not a regular file (a FIFO would block the
        read), not a mesh, no triangles, an STL that is neither binary nor
        ASCII or is malformed (:func:`fabkit.io.stlread.read_stl_triangles`
        names how), a triangle with NaN or infinite coordinates (named), or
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
    notes: list[str] = []
    if suffix == ".stl":
        from fabkit.io.stlread import StlError, read_stl_triangles

        try:
            triangles, notes = read_stl_triangles(data)
        except StlError as exc:
            raise InputError(f"{p}: {exc}") from None
        vertices = triangles.reshape(-1, 3)
        faces = np.arange(len(vertices), dtype=np.int64).reshape(-1, 3)
    else:
        vertices, faces, unit = _read_with_trimesh(p)
        if suffix == ".3mf" and unit is not None and unit not in ("millimeter", "millimeters", "mm"):
            scale = _mm_per_unit(p, unit)
            vertices = vertices * scale
            notes.append(f"the 3MF's unit is {unit}: read as {scale:g} mm per unit, as slicers do")
    import trimesh

    if len(faces) == 0:
        raise InputError(f"{p}: not a mesh (no triangles in the file)")
    _check_coordinates(p, vertices[faces])
    welded = trimesh.Trimesh(vertices, faces, process=True)
    return MeshFile(np.asarray(welded.vertices, dtype=np.float64), np.asarray(welded.faces, dtype=np.int64), notes)


#: The units a 3MF's ``<model unit=...>`` may name (3MF core specification 1.3), in mm.
THREEMF_UNITS_MM = {"micron": 1e-3, "millimeter": 1.0, "centimeter": 10.0, "inch": 25.4, "foot": 304.8, "meter": 1000.0}


def _mm_per_unit(p: Path, unit: str) -> float:
    if unit not in THREEMF_UNITS_MM:
        raise InputError(f"{p}: the 3MF's unit is {unit!r}; expected one of {', '.join(THREEMF_UNITS_MM)}")
    return THREEMF_UNITS_MM[unit]


def _read_with_trimesh(p: Path) -> tuple[np.ndarray, np.ndarray, str | None]:
    """3MF, OBJ, PLY, ... through trimesh, unwelded.

    Returns
    -------
    vertices : (n, 3) float64, the file's unit
    faces : (m, 3) int64, possibly empty
    unit : str or None
        The unit trimesh read from the file (a 3MF's ``<model unit=...>``), None when it names none.
    """
    import trimesh

    try:
        with np.errstate(all="ignore"):
            mesh = trimesh.load(str(p), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds on bad input
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{p}: not a mesh that can be read ({first})") from None
    faces = getattr(mesh, "faces", None)
    vertices = getattr(mesh, "vertices", None)
    if faces is None or vertices is None:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64), None
    unit = getattr(mesh, "units", None)
    return np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64), str(unit) if unit else None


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
        ``file``, ``mesh`` (vertex and face counts, the file's bounds in mm),
        ``placement`` (``offset_mm``, the shift that stood the part on the bed
        and centred it there, as a slicer places it, and its ``bounds_mm`` there:
        the checks and the positions in their messages are on the bed), ``checks``
        (list of check entries), ``ok`` (no check fails), ``printer`` (the
        resolved limits), ``material``, ``notes`` (what was assumed to read
        the file, as sentences) and ``images`` when ``renders``.

    Raises
    ------
    InputError
        The file is not a usable mesh.
    RecipeError
        Unknown profile, material or printer key.
    """
    from fabkit.report.checks import run_checks
    from fabkit.report.limits import resolve_material
    from fabkit.report.meshdata import PrintMesh

    limits = check_printer(profile, printer)
    mat = resolve_material(material, source="--material", profile=profile)
    from fabkit.meshops.manifold import NotASolid

    loaded = read_mesh_file(path)
    vertices, faces = loaded.vertices, loaded.faces
    offset = bed_placement(vertices, limits["bed_mm"])
    pm = PrintMesh(vertices + offset, faces, name=Path(path).name)
    try:
        run = run_checks(pm, limits, mat, slicer=slicer)
    except NotASolid as exc:  # the checks build the solid from the file: manifold3d refused it
        raise InputError(f"{path}: not a mesh that can be used: manifold3d refuses it ({exc.status})") from None
    moved = placement_phrase(float(offset[2]))
    if moved:
        for entry in run.checks:
            if entry["name"] == "fit":
                entry["message"] += f"; {moved}"
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    report: dict[str, Any] = {
        "file": str(path),
        "mesh": {"vertices": int(len(vertices)), "faces": int(len(faces)), "bounds_mm": [lo.tolist(), hi.tolist()]},
        "placement": {"offset_mm": offset.tolist(), "bounds_mm": pm.bounds.tolist()},
        "checks": run.checks,
        "ok": run.ok,
        "printer": limits,
        "material": mat,
        "notes": [*_published_note(Path(path)), *loaded.notes],
    }
    if renders:
        from fabkit.report.render import render_print_views

        report["images"] = render_print_views(pm, run.marks, limits)
    return report


def _published_note(path: Path) -> list[str]:
    """A sentence when ``path`` is a print fabkit published with its supports built in, unchanged since.

    Such a print's build checked the model apart from its supports. Checked
    here as one solid, like any STL, the supports' tips count as thin walls
    and the overhangs they hold as unheld, so the verdicts can differ: the
    sentence says where the build's own report is.
    """
    import hashlib
    import json

    from fabkit.pipeline.printfolder import read_record

    folder = path.resolve().parent
    record = read_record(folder)
    entry = (record or {}).get("files", {}).get(path.name)
    try:
        if entry is None or hashlib.sha256(path.read_bytes()).hexdigest() != entry["sha256"]:
            return []
        report = json.loads((folder / "report.json").read_bytes())
    except (OSError, ValueError):
        return []
    supports = (report.get("support") or {}).get("supports") if isinstance(report, dict) else None
    if not isinstance(supports, int) or supports <= 0:
        return []
    verdict = "printable" if report.get("ok") else "not printable"
    return [
        f"{path.name} is the print fabkit published in {folder.name}/, with its {supports} supports built in. "
        f"Its build checked the model apart from them and found it {verdict} (report.html there). "
        "Checked here as one solid, the supports' thin tips count as walls and the overhangs they hold as unheld."
    ]


def check_printer(profile: str = "fdm", overrides: dict | None = None, source: str = "--set") -> dict[str, Any]:
    """The printer limits of ``profile`` with ``overrides``, refused as a recipe's ``validate.printer`` would refuse them.

    :func:`fabkit.report.limits.resolve_printer` applies them (unknown keys,
    values that are not finite positive numbers, an FDM layer too thick for
    its nozzle), then the recipe's schema, :class:`fabkit.stages.validate.Printer`,
    holds every value to the same bounds as in a recipe (a layer of at least
    0.01 mm, walls up to 50 mm, ...). ``profile`` is chosen with ``--printer``,
    not as an override.

    Raises
    ------
    RecipeError
        One line: ``source``, the key, the value and what was expected.
    """
    from pydantic import ValidationError

    from fabkit.errors import RecipeError
    from fabkit.recipe import validation_error
    from fabkit.report.limits import PRINTER_KEYS, resolve_printer
    from fabkit.stages.validate import Printer

    if overrides and "profile" in overrides:
        raise RecipeError(source, "profile", f"chosen with --printer (fdm or resin), not --set; expected one of {list(PRINTER_KEYS)}")
    limits = resolve_printer(profile, overrides, source=source)
    given = {k: v for k, v in (overrides or {}).items() if v is not None}
    try:
        Printer.model_validate({"profile": profile, **{k: limits[k] for k in given}})
    except ValidationError as exc:
        raise validation_error(source, exc, given, Printer) from None
    return limits


def bed_placement(vertices: np.ndarray, bed_mm) -> np.ndarray:
    """The shift that places a part as a slicer does: lowest point on z = 0, bounding box centred on the bed.

    Parameters
    ----------
    vertices : (n, 3) float64, mm
    bed_mm : (3,) float, mm
        The build volume; the bed spans [0, x] x [0, y].

    Returns
    -------
    (3,) float64, mm
        Added to every vertex.
    """
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    bed = np.asarray(bed_mm, dtype=np.float64)
    return np.array([bed[0] / 2 - (lo[0] + hi[0]) / 2, bed[1] / 2 - (lo[1] + hi[1]) / 2, -lo[2]])


def placement_phrase(dz_mm: float) -> str:
    """How the part moved in z to stand on the bed, for the fit check's message; empty when it stood there (``BED_Z_TOL_MM``)."""
    from fabkit.report.limits import BED_Z_TOL_MM

    if abs(dz_mm) <= BED_Z_TOL_MM:
        return ""
    way = "lifted" if dz_mm > 0 else "dropped"
    return f"{way} {abs(dz_mm):.{1 if abs(dz_mm) >= 0.1 else 3}f} mm onto the bed, as a slicer places it"


def exit_code(report: dict) -> int:
    """0 when no check fails (warnings allowed), 1 otherwise."""
    return 0 if report.get("ok") else 1
