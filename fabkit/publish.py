"""Write a build's outputs to prints/NAME/.

Every file is written atomically (temporary file, then rename), report.json
last, so a slicer or a later build never sees a truncated file, and the
previous print stays in place until the new file replacing it is complete.
A manifest (``.fabkit-build.json``) records the stage keys the files were made
from; when they have not changed, nothing is rewritten.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fabkit import __version__
from fabkit.artifact import atomic_write_bytes
from fabkit.mesh import EDGE, Embedding, IntrinsicMesh, Solid

if TYPE_CHECKING:
    from fabkit.recipe import Recipe
    from fabkit.runner import Runner

MANIFEST = ".fabkit-build.json"


def publish(recipe: "Recipe", runner: "Runner", folder: Path) -> tuple[list[Path], dict, bool]:
    """Write what the recipe's ``make`` targets produce and the report; returns (paths, report, whether anything was written).

    ``print``: the STL, 3MF, the embedded surface, the renders and report.html;
    ``paper`` and ``crochet``: the files their stages carry (:mod:`fabkit.targets`),
    named ``NAME-paper.pdf`` and so on; always report.json, last.
    """
    folder = Path(folder)
    remove_stale_temporaries(folder)
    keys = {name: runner.plans[name].key for name in runner.order}
    manifest_path = folder / MANIFEST
    try:
        manifest = json.loads(manifest_path.read_text())
        if manifest.get("keys") == keys and all((folder / f).exists() for f in manifest.get("files", [])):
            report = json.loads((folder / "report.json").read_text())
            return [folder / f for f in manifest["files"]], report, False
    except (OSError, ValueError):
        pass

    files: list[tuple[str, bytes]] = []
    images: dict[str, bytes] = {}
    if "print" in recipe.make:
        files, report, images = _print_outputs(recipe, runner)
    else:
        report = compose_plain_report(recipe, runner)
    from fabkit.targets import target_outputs

    extra, sections = target_outputs(recipe, runner)
    files += extra
    report.update(sections)
    report["make"] = list(recipe.make)
    if "print" in recipe.make:
        from fabkit.report.html import render_html

        files.append(("report.html", render_html(report, images).encode("utf-8")))
    files.append(("report.json", (json.dumps(report, indent=2, sort_keys=True, default=_plain) + "\n").encode()))
    for fname, data in files:
        atomic_write_bytes(folder / fname, data)
    names = [f for f, _ in files]
    atomic_write_bytes(manifest_path, json.dumps({"keys": keys, "files": names}, indent=1).encode())
    return [folder / f for f in names], report, True


def _print_outputs(recipe: "Recipe", runner: "Runner") -> tuple[list[tuple[str, bytes]], dict, dict[str, bytes]]:
    """The print's files (STL, 3MF, PLY, renders), its report and the renders by name."""
    surface = IntrinsicMesh.from_artifact(runner.artifact("surface"))
    embedding = Embedding.from_artifact(runner.artifact("embed"))
    final = Solid.from_artifact(runner.artifact("support"))
    validate = runner.artifact("validate")
    report = compose_report(recipe, runner, surface, embedding, final, validate.info)

    from fabkit.io.stl import stl_bytes
    from fabkit.io.threemf import threemf_bytes
    from fabkit.io.ply import surface_ply_bytes

    images = {k[len("png_"):]: bytes(v.tobytes()) for k, v in sorted(validate.arrays.items()) if k.startswith("png_")}
    label_names = final.info.get("label_names") or surface.label_names
    files: list[tuple[str, bytes]] = [
        (f"{recipe.name}.stl", stl_bytes(final.vertices, final.faces)),
        (f"{recipe.name}.3mf", threemf_bytes(final.vertices, final.faces, final.face_labels, list(label_names))),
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


def remove_stale_temporaries(folder: Path) -> list[Path]:
    """Delete the temporary files a killed build left behind (``.NAME.*.tmp``); they are never outputs."""
    removed = []
    for tmp in Path(folder).glob(".*.tmp"):
        try:
            tmp.unlink()
            removed.append(tmp)
        except FileNotFoundError:
            pass
    return removed


def _plain(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)


def compose_plain_report(recipe, runner) -> dict:
    """report.json of a build that makes no print: the recipe, the surface when it was meshed, no checks."""
    report: dict = {
        "fabkit_version": __version__,
        "recipe": {"name": recipe.name, "file": str(recipe.path) if recipe.path else None, "settings": recipe.dump()},
        "checks": [],
        "ok": True,
    }
    if "surface" in runner.plans:
        surface = IntrinsicMesh.from_artifact(runner.artifact("surface"))
        info = {k: v for k, v in surface.to_artifact().info.items() if not isinstance(v, list) or len(v) < 64}
        info.update({"kind": recipe.surface.kind, "vertices": int(surface.n_vertices), "faces": int(len(surface.faces))})
        report["surface"] = info
    return report


def compose_report(recipe, runner, surface: IntrinsicMesh, embedding: Embedding, final: Solid, validate_info: dict) -> dict:
    """report.json: one section per stage plus the print and the checks."""
    stage_info = {name: dict(runner.artifact(name).info) for name in ("check", "thicken", "simplify", "support")}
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
        "embed": dict(embedding.info),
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
        },
        "validate": {k: v for k, v in validate_info.items() if k != "checks"},
        "checks": checks,
        "ok": ok,
    }
