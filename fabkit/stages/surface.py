"""Stage ``surface``: mesh the region and give every spring its exact intrinsic length.

The section is one of the surface kinds of :mod:`fabkit.surfaces`, chosen by
its ``kind`` key; the artifact is the kind's
:class:`~fabkit.mesh.IntrinsicMesh`.
"""

from __future__ import annotations

from typing import Annotated, Union

import numpy as np  # noqa: F401  (stage modules import only numpy and pydantic at top level)
from pydantic import Field, TypeAdapter

from fabkit.surfaces import section_types

VERSION = 1

_TYPES = section_types()

#: The surface section: one kind's Section, told apart by ``kind``.
Section = Annotated[Union[_TYPES], Field(discriminator="kind")] if len(_TYPES) > 1 else _TYPES[0]

_ADAPTER = TypeAdapter(Section)


def params(recipe) -> dict:
    """The surface section as JSON (every key, defaults included)."""
    return recipe.surface.model_dump(mode="json")


def run(params: dict, inputs: dict, progress):
    """Validate ``params`` back into the kind's Section and mesh it."""
    from fabkit.surfaces import generate

    import json

    # params are the JSON form of the section (params()); validating them as
    # JSON keeps strict mode happy with lists and ints-for-floats.
    section = _ADAPTER.validate_json(json.dumps(params))
    progress.update(f"meshing {section.kind}")
    mesh = generate(section)
    progress.update(f"meshed {section.kind}: {mesh.info.get('n_faces', len(mesh.faces))} faces")
    return mesh.to_artifact()
