"""Stage ``surface``: mesh the region and give every spring its exact intrinsic length.

The section is one of the surface kinds of :mod:`fabkit.surfaces`, chosen by
its ``kind`` key; the artifact is the kind's
:class:`~fabkit.mesh.IntrinsicMesh`.

A kind that reads a file (``mesh``: its module provides ``file_digest``) gets
two more parameters, which are not recipe keys: ``_base_dir``, the recipe's
folder that relative paths are read from, and ``_source_sha256``, the file's
digest, so that editing the file reruns the stage.
"""

from __future__ import annotations

import json
from typing import Annotated, Any, Union

from pydantic import Field, TypeAdapter

from fabkit.surfaces import generate, kind_module, section_types

VERSION = 2

_TYPES = section_types()

#: The surface section: one kind's Section, told apart by ``kind``.
Section = Annotated[Union[_TYPES], Field(discriminator="kind")] if len(_TYPES) > 1 else _TYPES[0]

_ADAPTER: TypeAdapter[Any] = TypeAdapter(Section)  # type: ignore[arg-type]  # Section is a union built at run time


def params(recipe) -> dict:
    """The surface section as JSON (every key, defaults included), plus the file facts of file kinds."""
    section = recipe.surface
    out = section.model_dump(mode="json")
    mod = kind_module(section.kind)
    if hasattr(mod, "file_digest"):
        base_dir = getattr(recipe, "base_dir", None)
        out["_base_dir"] = str(base_dir) if base_dir is not None else None
        out["_source_sha256"] = mod.file_digest(section, base_dir)
    return out


def section_from_params(params: dict):
    """The kind's Section from its JSON form (:func:`params`; keys starting with ``_`` are dropped).

    Validating them as JSON keeps strict mode happy with lists and ints-for-floats.
    """
    keys = {k: v for k, v in params.items() if not k.startswith("_")}
    return _ADAPTER.validate_json(json.dumps(keys))


def check_recipe(recipe, source: str) -> None:
    """The kind's own recipe-time check, where it has one (``mesh``: the file is there)."""
    hook = getattr(kind_module(recipe.surface.kind), "check_recipe", None)
    if hook is not None:
        hook(recipe.surface, recipe.base_dir, source)


def run(params: dict, inputs: dict, progress):
    """Validate ``params`` back into the kind's Section and mesh it."""
    section = section_from_params(params)
    progress.update(f"meshing {section.kind}")
    mesh = generate(section, base_dir=params.get("_base_dir"))
    progress.update(f"meshed {section.kind}: {len(mesh.faces)} faces")
    return mesh.to_artifact()
