"""Surface kinds: one module per ``surface.kind``, listed in :data:`KIND_MODULES`.

Each kind module provides

* ``Section``: its recipe section (a :class:`~fabkit.schema.SectionModel`
  with ``kind: Literal[<name>]``, every key defaulted and described);
* ``exact_area(section) -> float``: the exact area of the region, used to
  estimate the face count before meshing;
* ``generate(section) -> IntrinsicMesh``.

:func:`section_types`, :func:`estimate_faces` and :func:`generate` are what the
recipe schema, the face budget check and the surface stage call.
"""

from __future__ import annotations

import math

import importlib
from types import ModuleType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from pydantic import BaseModel

#: surface.kind -> implementing module
KIND_MODULES: dict[str, str] = {
    "disk": "fabkit.surfaces.disk",
    "strip": "fabkit.surfaces.strip",
    "pseudosphere": "fabkit.surfaces.pseudosphere",
    "annulus": "fabkit.surfaces.annulus",
    "cylinder": "fabkit.surfaces.cylinder",
    "geodesics": "fabkit.surfaces.geodesics",
    "tiling": "fabkit.surfaces.tiling",
    "mesh": "fabkit.surfaces.usermesh",
}


def kind_module(kind: str) -> ModuleType:
    """The module implementing ``kind``."""
    try:
        name = KIND_MODULES[kind]
    except KeyError:
        raise ValueError(f"unknown surface kind {kind!r}; expected one of {sorted(KIND_MODULES)}") from None
    return importlib.import_module(name)


def available_kinds() -> dict[str, ModuleType]:
    """Kind name -> module, for every kind whose module imports (in registry order)."""
    out = {}
    for kind, name in KIND_MODULES.items():
        try:
            out[kind] = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:  # the module exists but something it imports is missing
                raise
    return out


def section_types() -> tuple[type[BaseModel], ...]:
    """The ``Section`` classes of all available kinds."""
    return tuple(m.Section for m in available_kinds().values())


def _default_edge(section) -> float:
    mod = kind_module(section.kind)
    if getattr(section, "edge_length", None) is not None:
        return float(section.edge_length)
    return float(getattr(mod, "DEFAULT_EDGE"))


def _with_base_dir(fn, section, base_dir):
    """Call ``fn(section)``, passing ``base_dir`` too when ``fn`` takes it (kinds that read files)."""
    import inspect

    if base_dir is not None and "base_dir" in inspect.signature(fn).parameters:
        return fn(section, base_dir=base_dir)
    return fn(section)


def estimate_faces(section, base_dir=None) -> int | float:
    """Faces the section's mesh will have, about: area / area of an equilateral triangle of the edge length
    (for ``mesh: quad``, two faces per square of side the edge length).

    For kinds without a closed-form area (a user mesh) the module may provide
    its own ``estimate_faces(section[, base_dir])``, which is used instead;
    ``base_dir`` is the folder relative file paths are read from.
    """
    mod = kind_module(section.kind)
    if hasattr(mod, "estimate_faces"):
        return int(_with_base_dir(mod.estimate_faces, section, base_dir))
    from fabkit.hyperbolic import equilateral_triangle_area

    curvature = getattr(section, "curvature", -1)
    e = _default_edge(section)
    area = float(mod.exact_area(section))
    cell = e**2 / 2 if getattr(section, "mesh", "triangle") == "quad" else float(equilateral_triangle_area(e, curvature))
    count = area / cell if cell > 0 else math.inf
    return int(round(count)) if math.isfinite(count) else count  # inf: past counting (the budget refuses it)


def generate(section, base_dir=None):
    """Mesh the section: the :class:`~fabkit.mesh.IntrinsicMesh` of its kind.

    ``base_dir``: the folder relative file paths are read from (kinds that read files).
    """
    return _with_base_dir(kind_module(section.kind).generate, section, base_dir)
