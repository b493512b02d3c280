"""The pipeline's stages, in order, as a registry the runner, the CLI and the docs read.

Each stage lives in ``fabkit/stages/<name>.py`` and provides:

* ``VERSION: int``: bump it when the stage's output changes for the same input,
  so the runner rebuilds cached results (``tests/test_stage_versions.py``
  fails when the code a stage runs changes and its VERSION does not; then
  ``python tests/codegraph.py --update`` records the code anew);
* ``Section``: the pydantic model of its recipe section (every key optional,
  with a default and a description, which the recipe reference is made from);
* ``params(recipe) -> dict``: the effective, JSON-able parameters the stage
  uses, taken from its own section and any other it needs (embed reads the
  print scale and wall from ``thicken``). They, the version and the upstream
  artifacts' digests make the cache key, so whatever ``run`` reads must be here;
* ``run(params, inputs, progress) -> Artifact``: a pure function of
  ``params`` and ``inputs`` (upstream artifacts by stage name); no file I/O,
  no printing (``progress.update`` reports on long work).

Stage modules import only numpy and pydantic at module level, so that a build
with nothing to do starts fast; heavy libraries are imported inside ``run``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType


@dataclass(frozen=True)
class StageSpec:
    name: str
    needs: tuple[str, ...]
    summary: str

    @property
    def module(self) -> ModuleType:
        return importlib.import_module(f"fabkit.stages.{self.name}")


STAGES: tuple[StageSpec, ...] = (
    StageSpec("surface", (), "mesh the region and give every spring its exact intrinsic length"),
    StageSpec("embed", ("surface",), "find positions in R^3 whose edge lengths match the targets"),
    StageSpec("check", ("surface", "embed"), "find self-intersections and measure clearance at print scale"),
    StageSpec(
        "thicken",
        ("surface", "embed", "check"),
        "scale to mm and make a watertight solid of the wall thickness (refused where the clearance is below it)",
    ),
    StageSpec("simplify", ("thicken",), "reduce the face count, keeping the solid manifold"),
    StageSpec("support", ("simplify",), "orient, add base and supports, stand on z = 0"),
    StageSpec(
        "validate",
        ("surface", "embed", "check", "thicken", "simplify", "support"),
        "check printability and render the report's pictures",
    ),
    StageSpec(
        "paper",
        ("surface",),
        "cut the intrinsic mesh into pieces that flatten with little distortion and lay them out on pages with glue tabs",
    ),
    StageSpec("crochet", (), "write a round-by-round crochet pattern from the exact lengths of the surface's curves"),
)

STAGE_NAMES: tuple[str, ...] = tuple(s.name for s in STAGES)
BY_NAME = {s.name: s for s in STAGES}

#: ``make`` targets -> the stages whose artifacts they publish; the stages those need run too.
TARGETS: dict[str, tuple[str, ...]] = {
    "print": ("validate",),
    "paper": ("paper",),
    "crochet": ("crochet",),
}


def stages_for(targets) -> tuple[str, ...]:
    """The stages the ``make`` targets need, in pipeline order (each with everything upstream of it)."""
    wanted: set[str] = set()
    todo = [s for t in targets for s in TARGETS[t]]
    while todo:
        name = todo.pop()
        if name not in wanted:
            wanted.add(name)
            todo.extend(BY_NAME[name].needs)
    return tuple(n for n in STAGE_NAMES if n in wanted)
