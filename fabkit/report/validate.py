"""The validate stage's work: checks of the final print, surface fidelity, pictures.

:func:`validate` takes the upstream artifacts by stage name (``support`` is
the final print, in mm, on z = 0; ``surface``, ``embed`` and ``thicken`` give
the fidelity figures and the pictures of the surface) and returns the
artifact whose info holds the checks and whose ``png_*`` arrays hold the
pictures.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from fabkit.artifact import Artifact

if TYPE_CHECKING:
    from fabkit.report.meshdata import PrintMesh


#: What to change in the recipe when a check does not pass (shown with the message).
RECIPE_HINTS: dict[str, list[tuple[str, str]]] = {
    "solid": [("thicken.rim", "the thickened solid is broken: report it, or try thicken.rim: flat")],
    "intersections": [
        ("embed.clearance_mm", "the surface crosses itself at print scale: raise embed.clearance_mm or embed.repulsion"),
        ("thicken.thickness_mm", "lower thicken.thickness_mm"),
    ],
    "degenerate": [("simplify.max_faces", "lower simplify.max_faces or set simplify.tolerance_mm")],
    "thickness": [("thicken.thickness_mm", "raise thicken.thickness_mm (or validate.printer.min_wall_mm if your printer manages thinner walls)")],
    "overhang": [
        ("support.supports", "support.supports: auto"),
        ("support.spacing_mm", "a smaller support.spacing_mm"),
        ("support.orient", "support.orient: auto"),
    ],
    "islands": [
        ("support.supports", "support.supports: auto"),
        ("support.spacing_mm", "a smaller support.spacing_mm"),
        ("support.orient", "support.orient: auto"),
    ],
    "fit": [("thicken.size_mm", "lower thicken.size_mm, or set validate.printer.bed_mm to your bed")],
    "stability": [("support.base", "support.base: plate"), ("support.foot_diameter_mm", "a wider support.foot_diameter_mm")],
    "fidelity": [("embed.tolerance", "lower embed.tolerance.rms, raise embed.max_iterations or embed.time_limit_s")],
    "slicer": [("validate.slicer", "open the STL in PrusaSlicer to see why it refuses it")],
}

#: When a hint's alternative is already what the recipe says, it is left out: (key, value) -> test of the settings.
_ALREADY = {
    "support.supports": lambda s: s.get("supports") not in (None, "none"),
    "support.orient": lambda s: s.get("orient") == "auto",
    "support.spacing_mm": lambda s: s.get("supports") in (None, "slicer", "none"),
    "support.base": lambda s: s.get("base") == "plate",
    "support.foot_diameter_mm": lambda s: s.get("base") != "pedestal",
}


def hint_for(name: str, settings: dict | None = None, printer_overhang_deg: float | None = None) -> str | None:
    """The hint of a check that does not pass: its alternatives joined, less those the recipe already has.

    A recipe whose ``support.overhang_deg`` leans further than the printer's
    limit has its supports planned for overhangs the check calls unheld: the
    overhang hint says that first. A recipe that sets ``simplify.tolerance_mm``
    (``simplify_tolerance_mm``) hears of it first when its walls are thin.
    """
    settings = settings or {}
    alternatives = []
    tolerance = settings.get("simplify_tolerance_mm")
    if name == "thickness" and tolerance is not None:
        alternatives.append(f"a smaller simplify.tolerance_mm or none (now {tolerance:g} mm: its merge may have thinned the walls)")
    own = settings.get("overhang_deg")
    if name == "overhang" and own is not None and printer_overhang_deg is not None and own > printer_overhang_deg:
        alternatives.append(
            f"support.overhang_deg is {own:g}, beyond the printer's {printer_overhang_deg:g} deg: lower it, or leave it out "
            "to follow validate.printer"
        )
    for key, text in RECIPE_HINTS.get(name, []):
        test = _ALREADY.get(key)
        if settings and test is not None and test(settings):
            continue
        if key == "support.spacing_mm" and settings.get("spacing_mm") is not None:
            text += f" (now {settings['spacing_mm']:g} mm)"
        alternatives.append(text)
    return ", or ".join(alternatives) or None


def add_hints(checks: list[dict], settings: dict | None = None, printer_overhang_deg: float | None = None) -> None:
    """Give every check that does not pass the recipe keys that help (``hint``), leaving out what ``settings`` already has.

    A check that named its own hint (the slicer's, when it ran out of time) keeps it.

    ``settings``: the support section's ``supports``, ``orient``, ``spacing_mm``
    and ``base``, where the print came from a recipe, and ``overhang_deg``
    where the recipe sets one; ``printer_overhang_deg``: the limit the
    overhang check applied.
    """
    for c in checks:
        if c["status"] != "pass" and c["name"] in RECIPE_HINTS and not c["message"].startswith("not checked") and "hint" not in c:
            hint = hint_for(c["name"], settings, printer_overhang_deg)
            if hint:
                c["hint"] = hint


def print_mesh(solid) -> PrintMesh:
    """The support stage's solid as a PrintMesh, strut vertices as anchors.

    Faces labelled ``supports`` (``solid.info["label_names"]``) are the
    supports: their walls are not held to ``min_wall_mm`` nor their faces
    to the overhang limit (they are built to print: tips thin on purpose,
    branches within their lean). What holds up an overhang are the points
    where they touch the model (``solid.info["contacts_mm"]``; before those
    were recorded, every vertex of a support).
    """
    from fabkit.report.meshdata import PrintMesh

    names = list(solid.info.get("label_names") or [])
    anchors = strut_faces = None
    if "supports" in names:
        strut_faces = np.flatnonzero(solid.face_labels == names.index("supports"))
        if "contacts_mm" in solid.info:
            anchors = np.asarray(solid.info["contacts_mm"], np.float64).reshape(-1, 3)
        elif len(strut_faces):
            anchors = solid.vertices[np.unique(solid.faces[strut_faces].ravel())]
    return PrintMesh(solid.vertices, solid.faces, name="print", anchors=anchors, strut_faces=strut_faces)


def model_regions(upstream: Artifact) -> list[int]:
    """The labels of the model itself (rings, tiles, ...) in the support stage's print.

    The support stage keeps the labels of the solid it is handed (``upstream``,
    the simplify stage's artifact) and appends its own after them (``base``,
    ``supports``), so the model's are the first ones, whatever their names
    (the geodesics' comb has a band named ``base`` of its own).
    """
    names = list(upstream.info.get("label_names") or [])
    labels = upstream.arrays.get("face_labels")
    top = int(np.max(labels)) + 1 if labels is not None and len(labels) else 0
    return list(range(max(len(names), top)))


def _fidelity(inputs: dict[str, Artifact]):
    from fabkit.mesh import EDGE, Embedding, IntrinsicMesh
    from fabkit.report.checks.fidelity import check_fidelity, edge_residuals

    embed = Embedding.from_artifact(inputs["embed"])
    surface = IntrinsicMesh.from_artifact(inputs["surface"]) if "surface" in inputs else None
    kinds = surface.spring_kind if surface is not None else None
    res = edge_residuals(embed.residual, kinds)
    mean_edge = float(surface.rest[surface.spring_kind == EDGE].mean()) if surface is not None and len(surface.rest) else None
    scale = inputs["thicken"].info.get("scale_mm") if "thicken" in inputs else None
    return check_fidelity(embed.info, res, scale, mean_edge), surface, embed, res


def validate(
    section: Any,
    inputs: dict[str, Artifact],
    progress=None,
    *,
    reach_mm: float | None = None,
    supports_in_slicer: bool = False,
    handoff_overhang_deg: float | None = None,
    support_settings: dict | None = None,
) -> Artifact:
    """Check the final print and render the report's pictures.

    Parameters
    ----------
    section : fabkit.stages.validate.Section
        The recipe's validate section, parsed by the stage (``printer``,
        ``material``, ``slicer``, ``renders``).
    inputs : dict of Artifact
        By stage name; ``support`` is required.
    progress : fabkit.progress.Progress, optional
    reach_mm : float or None
        How far a strut tip holds up an overhang, mm; None without struts.
    supports_in_slicer : bool
        Overhangs and islands warn instead of failing.
    handoff_overhang_deg : float or None
        ``support.supports: slicer``: the overhang limit, degrees from the
        vertical, of the hand-off's settings.
    support_settings : dict or None
        The support section's keys that the hints must not propose again.

    Returns
    -------
    Artifact
        ``info``: ``checks`` (list of check entries), ``ok`` (no check
        fails), ``printer`` (the resolved limits), ``material`` (the
        material's figures and fabkit's estimate), ``render_errors`` (pictures
        that could not be made), and with ``support.supports: slicer`` on an
        FDM printer ``handoff``: the PrusaSlicer ``settings`` the 3MF carries
        (:func:`fabkit.io.slicer_config.handoff_settings`) and ``offset_mm``,
        where the 3MF places the print (the bed's middle). ``arrays``: ``png_<name>`` uint8 PNG bytes.
    """
    from fabkit.mesh import Solid
    from fabkit.report.checks import run_checks
    from fabkit.report.limits import resolve_material, resolve_printer

    printer = resolve_printer(section.printer.profile, section.printer.model_dump(exclude={"profile"}))
    material = resolve_material(section.material, profile=section.printer.profile)
    handoff: dict[str, Any] | None = None
    if handoff_overhang_deg is not None and printer["profile"] == "fdm":
        from fabkit.io.slicer_config import handoff_settings

        bx, by, _ = printer["bed_mm"]
        handoff = {"settings": handoff_settings(printer, material, handoff_overhang_deg), "offset_mm": [bx / 2, by / 2, 0.0]}
    final = Solid.from_artifact(inputs["support"])
    pm = print_mesh(final)
    pm.anchor_reach_mm = float(reach_mm) if reach_mm else 0.0
    run = run_checks(
        pm, printer, material, slicer=section.slicer, progress=progress,
        supports_in_slicer="slicer" if handoff_overhang_deg is not None else bool(supports_in_slicer),
        handoff=handoff["settings"] if handoff else None,
    )
    checks = list(run.checks)
    surface = embed = res = None
    if "embed" in inputs:
        found, surface, embed, res = _fidelity(inputs)
        checks.append(found.entry)
    ok = all(c["status"] != "fail" for c in checks)
    add_hints(checks, support_settings, printer["overhang_deg"])

    mat_info: dict[str, Any] = dict(material)
    for c in checks:
        if c["name"] == "material" and "estimate" in c:
            mat_info["estimate"] = c["estimate"]
        if c["name"] == "slicer" and "slicer" in c:
            mat_info["slicer"] = c["slicer"]

    arrays: dict[str, np.ndarray] = {}
    errors: dict[str, str] = {}
    if section.renders:
        painted = _painting(final, inputs.get("simplify"))
        images = render_all(pm, run.marks, printer, surface, embed, res, errors, progress, painted)
        from fabkit.report.render import png_arrays

        arrays = png_arrays(images)
    from fabkit.report.render import legend

    info = {"checks": checks, "ok": ok, "printer": printer, "material": mat_info}
    if handoff is not None:
        info["handoff"] = handoff
    info["print_legend"] = [name for name, _ in legend(run.marks, pm)]  # what the print views mark
    if errors:
        info["render_errors"] = errors
    why = f"pictures not made: {'; '.join(f'{k} ({v})' for k, v in errors.items())}" if errors else ""
    return Artifact(arrays=arrays, info=info, transient=why)


def _painting(final, upstream: Artifact | None) -> dict | None:
    """How the 3MF paints the print (labels, names, extruder and colour per label), or None when it is not painted."""
    from fabkit.io.threemf import label_colours, region_extruders

    labels = np.asarray(final.face_labels, np.int64)
    names = list(final.info.get("label_names") or [])
    n = max(len(names), int(labels.max(initial=-1)) + 1)
    regions = model_regions(upstream) if upstream is not None else None
    extruder = region_extruders(labels, n, regions)
    if not extruder.any():
        return None
    names += [f"region {i}" for i in range(len(names), n)]
    return {"face_labels": labels, "label_names": names, "extruder": extruder, "colours": label_colours(labels, n, regions)}


def render_all(pm, marks, printer, surface, embed, edge_residual, errors: dict, progress=None, painted: dict | None = None) -> dict[str, bytes]:
    """Every picture that can be made; a picture that fails is named in ``errors`` with its reason.

    ``painted`` (from :func:`_painting`) adds ``colours``: the print in the
    colours of its regions, as the 3MF paints them.
    """
    from fabkit.mesh import EDGE
    from fabkit.report import render

    images: dict[str, bytes] = {}
    try:
        render.load_pyvista()  # first, with Ctrl-C held: VTK's import cut short fails as an ImportError, or crashes
    except ImportError as exc:
        errors["pictures"] = f"{type(exc).__name__}: {exc}"
        return images
    jobs = []
    if surface is not None and embed is not None:
        edges = surface.springs[surface.spring_kind == EDGE]
        if edge_residual is None or len(edge_residual) != len(edges):
            edge_residual = np.zeros(len(edges))
        jobs.append(("residual", lambda: {"residual": render.render_residual(embed.positions, surface.faces, edges, edge_residual)}))
        jobs.append(("poincare", lambda: {"poincare": render.render_model(surface.uv, surface.model, edges, edge_residual)}))
    jobs.append(("print", lambda: render.render_print_views(pm, marks, printer)))
    if painted is not None:
        jobs.append(("colours", lambda: {"colours": render.render_colours(pm, **painted)}))
    for name, job in jobs:
        if progress is not None:
            progress.update(f"render {name}")
        try:
            images.update(job())
        except Exception as exc:  # a missing picture must not lose the checks
            errors[name] = f"{type(exc).__name__}: {exc}"
    return images
