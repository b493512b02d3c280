"""What the ``make`` targets other than ``print`` publish: files carried as bytes in their stage's artifact.

A stage such as ``paper`` or ``crochet`` returns :func:`files_artifact`: its
files (``paper.pdf``, ``crochet.txt``, ...) as uint8 arrays named
``file/<name>``, and its ``report.json`` section as the info. The publish
step writes them as ``NAME-<name>`` (:func:`target_outputs`) beside the print,
without knowing what they are.
"""

from __future__ import annotations

import numpy as np

from fabkit.artifact import Artifact

PREFIX = "file/"


def files_artifact(files: dict[str, bytes], report: dict) -> Artifact:
    """An artifact holding ``files`` (name -> bytes) and ``report`` (the target's report section) as info."""
    arrays = {PREFIX + name: np.frombuffer(data, dtype=np.uint8).copy() for name, data in files.items()}
    return Artifact(arrays=arrays, info={"report": report, "files": sorted(files)})


def artifact_files(art: Artifact) -> list[tuple[str, bytes]]:
    """The ``(name, bytes)`` files of a :func:`files_artifact`, in name order."""
    return [(name, art.arrays[PREFIX + name].tobytes()) for name in art.info.get("files", [])]


def target_outputs(recipe, load) -> tuple[list[tuple[str, bytes]], dict]:
    """The files (``NAME-<name>``, bytes) and report sections of the recipe's targets other than ``print``;
    ``load``: a stage's artifact by name."""
    from fabkit.stages import TARGETS

    files: list[tuple[str, bytes]] = []
    sections: dict = {}
    for target in recipe.make:
        if target == "print":
            continue
        for stage in TARGETS[target]:
            art = load(stage)
            files += [(f"{recipe.name}-{name}", data) for name, data in artifact_files(art)]
            sections[target] = dict(art.info.get("report", {}))
    return files, sections
