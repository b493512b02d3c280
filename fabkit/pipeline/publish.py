"""Write a build's outputs to prints/NAME/, as a whole.

The files are made in memory and handed to :func:`fabkit.pipeline.printfolder.replace`,
which writes them into a sibling folder and swaps it in by renaming, under the
print's lock, then writes the build record (the stage keys and each file's
size and sha256). A later build with the same keys rewrites nothing while
every file still matches its record; a file truncated, edited or deleted since
makes it republish the whole folder.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np

from fabkit import __version__
from fabkit.artifact import artifact_files
from fabkit.pipeline import printfolder
from fabkit.mesh import EDGE, Embedding, IntrinsicMesh, Solid

if TYPE_CHECKING:
    from fabkit.artifact import Artifact
    from fabkit.recipe import Recipe

#: a stage's name -> its artifact (loaded from the cache or run as it is asked for)
Loader = Callable[[str], "Artifact"]

#: The pictures the validate stage may render (``NAME.png``), fabkit's even when a variant has none.
RENDER_NAMES = ("residual", "poincare", "print", "islands", "colours")


def written_by(name: str) -> set[str]:
    """Every file name a build of NAME may write in prints/NAME/, the renders included."""
    return set(outputs_for(name)) | {f"{n}.png" for n in RENDER_NAMES}


def outputs_for(name: str) -> list[str]:
    """Every file name fabkit may write in prints/NAME/ (a print's and each target's); the renders aside."""
    from fabkit.stages import TARGETS

    out = [f"{name}.stl", f"{name}.3mf", "surface.ply", "report.html", "report.json"]
    out += [f"{name}-{target}.{ext}" for target in TARGETS if target != "print" for ext in TARGET_EXTENSIONS]
    return out


#: The kinds of file the targets other than print write (``NAME-paper.pdf``, ``NAME-crochet.txt``, ...).
TARGET_EXTENSIONS = ("pdf", "svg", "txt", "png")


def publish(
    recipe: "Recipe", keys: dict[str, str | None], load: Loader, folder: Path, verified=None, notes: list[str] | None = None
) -> tuple[list[Path], dict, bool]:
    """Write what the recipe's ``make`` targets produce and the report; returns (paths, report, whether anything was written).

    ``print``: the STL, 3MF, the embedded surface, the renders and report.html
    (with ``support.supports: slicer`` the 3MF also carries the PrusaSlicer
    settings validate chose, ``validate.info["handoff"]``);
    ``paper`` and ``crochet``: the files their stages carry (:func:`fabkit.artifact.files_artifact`),
    named ``NAME-paper.pdf`` and so on; always report.json, last.

    Nothing is written when the folder already holds this build's files as
    recorded (``verified``: what :func:`fabkit.pipeline.printfolder.verify` said of it
    already, if the caller asked). Otherwise the folder is replaced as a whole
    under the print's lock; a note appended to ``notes`` says why it was
    republished when it held a damaged copy of this build.

    ``keys``: every stage built and its cache key, in order (the print's
    build record); ``load``: a stage's artifact by name.
    """
    folder = Path(folder)
    prints, name = folder.parent, folder.name
    notes = notes if notes is not None else []
    why, report = verified if verified is not None else printfolder.verify(folder, keys, read="report.json")
    # up to date, and nobody replacing it: a build publishing this print right now (another variant)
    # is waited for, and what it leaves is checked again under the lock
    if why is None and not printfolder.has_leftovers(prints, name) and not printfolder.is_busy(prints, name):
        if verified is not None:
            # said before the stages ran: a build that has replaced the folder since, and let go of its
            # lock before the look above, is only seen by looking again
            why, report = printfolder.verify(folder, keys, read="report.json")
        if why is None:
            return _up_to_date(folder, report)  # type: ignore[arg-type]  # verify gives the report when why is None
    writes = written_by(name)
    with printfolder.locked(prints, name):
        notes.extend(printfolder.recover(prints, name))
        printfolder.require_publishable(prints, name, writes)
        why, report = printfolder.verify(folder, keys, read="report.json")
        if why is None:  # another build published the same print while this one waited for the lock
            return _up_to_date(folder, report)  # type: ignore[arg-type]  # verify gives the report when why is None
        record = printfolder.read_record(folder)
        if record is not None and record["keys"] == keys:
            notes.append(f"{folder}/: {why}; republished")
        files, report = _files(recipe, keys, load)
        if report.get("ok") is False and _passed(folder):
            notes.append(
                f"{folder}/ held a print that passed its checks, now replaced by this one, which does not; the cache keeps "
                "the passing one: build the recipe as it was to publish it again in seconds"
            )
        printfolder.replace(prints, name, files, keys, writes)
    return [folder / f for f, _ in files], report, True


def _passed(folder: Path) -> bool:
    """The folder holds a print whose report says it passed its checks (read as recorded; anything else: False)."""
    record = printfolder.read_record(folder)
    if record is None or "report.json" not in record["files"]:
        return False
    try:
        return json.loads((folder / "report.json").read_text(encoding="utf-8")).get("ok") is True
    except (OSError, ValueError, AttributeError):
        return False


def _up_to_date(folder: Path, report: bytes) -> tuple[list[Path], dict, bool]:
    record = printfolder.read_record(folder)
    files = list(record["files"]) if record is not None else []
    return [folder / f for f in files], json.loads(report), False


def _files(recipe: "Recipe", keys: dict, load: Loader) -> tuple[list[tuple[str, bytes]], dict]:
    """The folder's files, (name, bytes) in order, and the report."""
    files: list[tuple[str, bytes]] = []
    images: dict[str, bytes] = {}
    if "print" in recipe.make:
        files, report, images = _print_outputs(recipe, load)
    else:
        report = compose_plain_report(recipe, keys, load)
    extra, sections = target_outputs(recipe, load)
    files += extra
    report.update(sections)
    report["make"] = list(recipe.make)
    if "print" in recipe.make:
        from fabkit.report.html import render_html

        files.append(("report.html", render_html(report, images).encode("utf-8")))
    files.append(("report.json", (json.dumps(report, indent=2, sort_keys=True, default=_plain) + "\n").encode()))
    return files, report


def _print_outputs(recipe: "Recipe", load: Loader) -> tuple[list[tuple[str, bytes]], dict, dict[str, bytes]]:
    """The print's files (STL, 3MF, PLY, renders), its report and the renders by name."""
    surface = IntrinsicMesh.from_artifact(load("surface"))
    embedding = Embedding.from_artifact(load("embed"))
    final = Solid.from_artifact(load("support"))
    validate = load("validate")
    report = compose_report(recipe, load, surface, embedding, final, validate.info)

    from fabkit.io.ply import surface_ply_bytes
    from fabkit.io.stl import stl_bytes
    from fabkit.io.threemf import threemf_bytes

    images = {k[len("png_"):]: bytes(v.tobytes()) for k, v in sorted(validate.arrays.items()) if k.startswith("png_")}
    from fabkit.report.validate import model_regions

    label_names = final.info.get("label_names") or surface.label_names
    handoff = validate.info.get("handoff") or {}  # support.supports: slicer: the 3MF switches the slicer's supports on
    regions = model_regions(load("simplify"))  # base and supports print with extruder 1, unpainted
    files: list[tuple[str, bytes]] = [
        (f"{recipe.name}.stl", stl_bytes(final.vertices, final.faces)),
        (
            f"{recipe.name}.3mf",
            threemf_bytes(
                final.vertices, final.faces, final.face_labels, list(label_names), regions=regions, title=recipe.name,
                slicer_config=handoff.get("settings"), offset_mm=handoff.get("offset_mm"),
            ),
        ),
        (
            "surface.ply",
            surface_ply_bytes(
                embedding.positions,
                surface.uv,
                surface.faces,
                comments=(f"model {surface.model}", f"recipe {recipe.name}"),
            ),
        ),
    ]
    files += [(f"{name}.png", data) for name, data in images.items()]
    return files, report, images


def _colour_regions(final: Solid, load: Loader) -> dict:
    """``filaments`` the 3MF needs and ``colour_regions``, the painted regions' names in extruder order."""
    from fabkit.io.threemf import region_extruders
    from fabkit.report.validate import model_regions

    names = list(final.info.get("label_names") or [])
    n = max(len(names), int(final.face_labels.max(initial=-1)) + 1)  # type: ignore[union-attr]  # Solid sets face_labels
    names += [f"region {i}" for i in range(len(names), n)]
    extruder = region_extruders(final.face_labels, n, model_regions(load("simplify")))  # type: ignore[arg-type]  # Solid sets face_labels
    order = np.argsort(extruder, kind="stable")
    painted = [names[i] for i in order if extruder[i]]
    return {"filaments": max(1, len(painted)), "colour_regions": painted}


def _plain(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)


def compose_plain_report(recipe, keys: dict, load: Loader) -> dict:
    """report.json of a build that makes no print: the recipe, the surface when it was meshed, no checks."""
    report: dict = {
        "fabkit_version": __version__,
        "recipe": {"name": recipe.name, "file": str(recipe.path) if recipe.path else None, "settings": recipe.dump()},
        "checks": [],
        "ok": True,
    }
    if "surface" in keys:
        surface = IntrinsicMesh.from_artifact(load("surface"))
        info = {k: v for k, v in surface.to_artifact().info.items() if not isinstance(v, list) or len(v) < 64}
        info.update({"kind": recipe.surface.kind, "vertices": int(surface.n_vertices), "faces": int(len(surface.faces))})
        report["surface"] = info
    return report


def compose_report(recipe, load: Loader, surface: IntrinsicMesh, embedding: Embedding, final: Solid, validate_info: dict) -> dict:
    """report.json: one section per stage plus the print and the checks."""
    # each section: the stage's figures and its own timings (kept out of the artifact's digest)
    stage_info = {name: {**load(name).info, **load(name).timings} for name in ("check", "thicken", "simplify", "support")}
    edges = surface.spring_kind == EDGE
    surf_info = {k: v for k, v in surface.to_artifact().info.items() if not isinstance(v, list) or len(v) < 64}
    surf_info.update(
        {
            "kind": recipe.surface.kind,
            "vertices": int(surface.n_vertices),
            "faces": int(len(surface.faces)),
            "edges": int(edges.sum()),
            "springs": int(len(surface.springs)),
        }
    )
    thicken = stage_info["thicken"]
    extents = (final.vertices.max(axis=0) - final.vertices.min(axis=0)).tolist() if len(final.vertices) else [0, 0, 0]
    checks = list(validate_info.get("checks", []))
    ok = bool(validate_info.get("ok", all(c.get("status") != "fail" for c in checks)))
    return {
        "fabkit_version": __version__,
        "recipe": {"name": recipe.name, "file": str(recipe.path) if recipe.path else None, "settings": recipe.dump()},
        "surface": surf_info,
        "embed": {**embedding.info, **load("embed").timings},
        "check": stage_info["check"],
        "thicken": thicken,
        "simplify": stage_info["simplify"],
        "support": stage_info["support"],
        "print": {
            "file": f"{recipe.name}.stl",
            "scale_mm": thicken.get("scale_mm"),
            "thickness_mm": thicken.get("thickness_mm"),
            "extents_mm": [round(float(e), 3) for e in extents],
            "faces": int(len(final.faces)),
            "min_z_mm": float(final.vertices[:, 2].min()) if len(final.vertices) else None,
            **_colour_regions(final, load),
        },
        "validate": {k: v for k, v in validate_info.items() if k != "checks"},
        "checks": checks,
        "ok": ok,
    }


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
