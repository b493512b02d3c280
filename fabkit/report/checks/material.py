"""Material and print time: fabkit's own estimate, and PrusaSlicer's figures when asked.

The estimate (:func:`estimate_print`) follows what PrusaSlicer 2.5 does with
its default settings, layer by layer, from the layers the island check slices
(each layer's regions, area, and the length of its loops):

* FDM: each loop (outline or hole) gets up to 3 perimeters of
  ``1.125 x nozzle`` lines, laid ``width - layer (1 - pi/4)`` apart; the
  outermost one at 30 mm/s, the inner ones at 60 mm/s, and every perimeter
  of a loop at most 41 mm long (radius 6.5 mm: a strut, a branch, a small
  hole) at 15 mm/s. What the perimeters leave is infill: solid (20 mm/s)
  within 3 layers of a top or bottom surface (:func:`skin_per_layer`), 20 %
  sparse (80 mm/s) deeper in. The first layer prints at 30 mm/s at most. A layer takes at least 5 s
  (the slicer slows a short layer down to let it cool). On top of the
  moves at their set speeds come three fitted constants:
  :data:`MOTION_FACTOR` (acceleration and corners: the moves take that much
  longer), :data:`REGION_S` per region per layer (travel to it, retraction,
  the seam) and :data:`LAYER_S` per layer (the layer change). Filament is
  the printed volume (the area each layer covers times its height) over the
  filament's cross-section.
* Resin: the solid volume cures (no infill); time = 8 s per layer
  (2.5 s exposure, 5.5 s peel and settle).

The three constants are fitted to PrusaSlicer 2.5's G-code estimates of the
gallery's prints at 0.2 mm layers (``python benchmarks/estimate.py --fit``,
whose table is in benchmarks/README.md); the estimate is for the printer's
layer height, and so is the PrusaSlicer run beside it.

:func:`slice_with_prusaslicer` runs ``prusa-slicer --export-gcode`` in a
temporary folder and reads the G-code's own ``estimated printing time`` and
``filament used`` comments, and counts the layers that print support
material (``;TYPE:Support material`` comments). With ``support.supports:
slicer`` it slices the hand-off itself: a 3MF carrying the settings that
switch the slicer's supports on.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import time
import tempfile
from pathlib import Path

import numpy as np

from fabkit.report.meshdata import PrintMesh
from fabkit.report.result import Finding, make_entry, not_checked

#: PrusaSlicer 2.5's defaults the estimate follows (counts, fractions, mm/s).
PERIMETERS = 3
SOLID_LAYERS = 3
EXTRUSION_WIDTH_PER_NOZZLE = 1.125
INFILL = 0.20
EXTERNAL_PERIMETER_MM_S = 30.0
PERIMETER_MM_S = 60.0
SMALL_PERIMETER_MM_S = 15.0
SOLID_INFILL_MM_S = 20.0
INFILL_MM_S = 80.0
FIRST_LAYER_MM_S = 30.0
MIN_LAYER_S = 5.0

#: Fitted to PrusaSlicer 2.5's estimates of the 17 gallery prints at 0.2 mm
#: (benchmarks/estimate.py --fit: 1.063, 0.204 s, 0.596 s, rounded here). The
#: same three for every print; with them the ratio to PrusaSlicer's time runs
#: 0.96-1.07 over the gallery, and 0.95-1.07 for each print left out of the
#: fit (benchmarks/README.md#estimate).
MOTION_FACTOR = 1.06
REGION_S = 0.20
LAYER_S = 0.6

RESIN_LAYER_S = 8.0

SLICER_TIMEOUT_S = 600

#: PrusaSlicer's G-code comment before support extrusions (``... interface`` too).
SUPPORT_TYPE = ";TYPE:Support material"


def layer_times(
    layers: np.ndarray, layer_mm: float, nozzle_mm: float, skin_mm2, constants: tuple[float, float, float] | None = None
) -> dict:
    """The FDM estimate's time of every layer and the volume it prints.

    Parameters
    ----------
    layers : (k, 4) float64
        Per layer, from the bed up: regions, area (mm^2), length of its loops
        and of its small loops (mm), as :func:`fabkit.report.checks.layers.layer_table` gives them.
    layer_mm, nozzle_mm : float, mm
    skin_mm2 : (k,) float64 or float, mm^2
        Per layer, the area of the top and bottom surfaces (seen from above)
        within ``SOLID_LAYERS`` of it, where the infill is solid
        (:func:`skin_per_layer`); a float is the whole print's, spread evenly.
    constants : (3,) float, optional
        ``MOTION_FACTOR``, ``REGION_S``, ``LAYER_S`` (the fit tries others).

    Returns
    -------
    dict
        ``time_s`` (k,) seconds per layer, ``printed_mm3`` and the parts:
        ``perimeter_mm`` and ``small_perimeter_mm`` (line lengths),
        ``infill_area_mm2`` (summed over layers), ``solid_fraction``.
    """
    motion, region_s, layer_s = (MOTION_FACTOR, REGION_S, LAYER_S) if constants is None else constants
    t = np.asarray(layers, dtype=np.float64).reshape(-1, 4)
    regions, area, loops, small = t.T
    width = EXTRUSION_WIDTH_PER_NOZZLE * nozzle_mm
    spacing = width - layer_mm * (1.0 - np.pi / 4.0)  # PrusaSlicer's line spacing: lines overlap by their rounded sides
    cover = np.minimum(area, PERIMETERS * spacing * loops)
    lines = cover / spacing
    external = np.minimum(loops, lines)
    frac_small = np.divide(small, loops, out=np.zeros_like(loops), where=loops > 0)
    infill = area - cover
    if np.ndim(skin_mm2) == 0:
        skin_mm2 = np.full(len(t), SOLID_LAYERS * float(skin_mm2) / max(len(t), 1))
    solid = np.minimum(infill, np.asarray(skin_mm2, dtype=np.float64)[: len(t)]) / np.maximum(infill, 1e-12)
    first = np.zeros(len(t), dtype=bool)
    first[:1] = True
    cap = np.where(first, FIRST_LAYER_MM_S, np.inf)
    moves = (
        external * (1 - frac_small) / np.minimum(EXTERNAL_PERIMETER_MM_S, cap)
        + (lines - external) * (1 - frac_small) / np.minimum(PERIMETER_MM_S, cap)
        + lines * frac_small / np.minimum(SMALL_PERIMETER_MM_S, cap)
        + solid * infill / spacing / np.minimum(SOLID_INFILL_MM_S, cap)
        + (1 - solid) * INFILL * infill / spacing / np.minimum(INFILL_MM_S, cap)
    )
    time_s = motion * moves + region_s * regions + layer_s
    time_s = np.where(area > 0, np.maximum(time_s, MIN_LAYER_S), 0.0)
    printed = layer_mm * float((cover + infill * (solid + (1 - solid) * INFILL)).sum())
    return {
        "time_s": time_s,
        "printed_mm3": printed,
        "perimeter_mm": float((lines * (1 - frac_small)).sum()),
        "small_perimeter_mm": float((lines * frac_small).sum()),
        "infill_area_mm2": float(infill.sum()),
        "solid_fraction": float((solid * infill).sum() / max(float(infill.sum()), 1e-12)),
    }


def skin_per_layer(pm: PrintMesh, n_layers: int, layer_mm: float) -> np.ndarray:
    """(n_layers,) float64, mm^2: the top and bottom area within ``SOLID_LAYERS`` of each layer.

    Each face counts with its area seen from above (area x |n_z|) in the
    layer its centroid lies in: a face looking up makes that layer and the
    ``SOLID_LAYERS - 1`` below it solid, one looking down that layer and the
    ones above, as a slicer's top and bottom shells.
    """
    nz = pm.face_normals[:, 2]
    seen = pm.face_areas * np.abs(nz)
    k = np.clip(np.floor((pm.centroids[:, 2] - pm.z_min) / layer_mm).astype(np.int64), 0, max(n_layers - 1, 0))
    up = np.bincount(k[nz > 0], seen[nz > 0], minlength=n_layers)[:n_layers]
    down = np.bincount(k[nz < 0], seen[nz < 0], minlength=n_layers)[:n_layers]
    out = np.zeros(n_layers)
    for j in range(SOLID_LAYERS):
        out[: n_layers - j] += up[j:]
        out[j:] += down[: n_layers - j]
    return out


def estimate_print(
    volume_mm3: float,
    area_mm2: float,
    height_mm: float,
    printer: dict,
    material: dict,
    region_layers: int | None = None,
    layers: np.ndarray | None = None,
    skin_mm2=None,
) -> dict:
    """fabkit's estimate of material and print time.

    Parameters
    ----------
    volume_mm3 : float, mm^3
        Solid volume.
    area_mm2 : float, mm^2
        Surface area.
    height_mm : float, mm
    printer, material : dict
        As from :func:`fabkit.report.limits.resolve_printer` / ``resolve_material``.
    region_layers : int, optional
        Connected regions summed over all layers (the island check counts
        them); one per layer when not given. Used only without ``layers``.
    layers : (k, 4) float64, optional
        The sliced layers (see :func:`layer_times`). Without them, every layer
        is taken alike: the volume's mean area, the side walls' area over the
        height as loop length, no small loops.
    skin_mm2 : (k,) float64 or float, mm^2, optional
        Per layer, the top and bottom area within reach (see
        :func:`layer_times`), or the whole print's; default half the surface
        area.

    Returns
    -------
    dict
        ``volume_mm3``, ``printed_mm3`` (what is deposited or cured),
        ``mass_g``, ``filament_m`` (None for resin), ``layers``,
        ``region_layers``, ``layer_mm`` (the layer height the figures are
        for), ``time_s``.
    """
    h = printer["layer_mm"]
    n_layers = int(np.ceil(height_mm / h)) if height_mm > 0 else 0
    if printer["profile"] == "resin":
        printed = volume_mm3
        time_s = n_layers * RESIN_LAYER_S
    else:
        skin = 0.5 * area_mm2 if skin_mm2 is None else skin_mm2
        if layers is None:
            per = max(n_layers, 1)
            regions = (n_layers if region_layers is None else max(int(region_layers), n_layers)) / per
            side = max(area_mm2 - float(np.sum(skin)) / (SOLID_LAYERS if np.ndim(skin) else 1), 0.0)
            layers = np.tile([regions, volume_mm3 / max(height_mm, h), side / max(height_mm, h), 0.0], (n_layers, 1))
        else:
            layers = np.asarray(layers, dtype=np.float64).reshape(-1, 4)
            region_layers = int(layers[:, 0].sum())
            n_layers = len(layers)
        parts = layer_times(layers, h, printer["nozzle_mm"], skin)
        printed = parts["printed_mm3"]
        time_s = float(parts["time_s"].sum())
    d = material.get("filament_mm")
    filament_m = printed / (np.pi * (d / 2) ** 2) / 1000.0 if d else None
    return {
        "volume_mm3": float(volume_mm3),
        "printed_mm3": float(printed),
        "mass_g": float(printed / 1000.0 * material["density_g_cm3"]),
        "filament_m": None if filament_m is None else float(filament_m),
        "layers": n_layers,
        "region_layers": region_layers,
        "layer_mm": float(h),
        "time_s": float(time_s),
    }


def fmt_duration(seconds: float) -> str:
    """``1 h 05 min`` / ``12 min`` / ``40 s``."""
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600} h {(s % 3600) // 60:02d} min"
    if s >= 60:
        return f"{s // 60} min"
    return f"{s} s"


def _parse_duration(text: str) -> float:
    """PrusaSlicer's ``1d 2h 3m 4s`` to seconds."""
    units = {"d": 86400, "h": 3600, "m": 60, "s": 1}
    return float(sum(int(n) * units[u] for n, u in re.findall(r"(\d+)\s*([dhms])", text)))


def parse_gcode_figures(gcode: str) -> dict:
    """The slicer's own figures from G-code comments.

    Returns
    -------
    dict
        ``time_s``, ``filament_mm``, ``filament_cm3``, ``filament_g`` (any
        missing key is absent), and ``support_layers``: how many layers
        (``;LAYER_CHANGE``) print support material or its interface.
    """
    out: dict = {"support_layers": sum(SUPPORT_TYPE in layer for layer in gcode.split(";LAYER_CHANGE")[1:])}
    m = re.search(r"^; estimated printing time \(normal mode\) = (.+)$", gcode, re.M)
    if m:
        out["time_s"] = _parse_duration(m.group(1))
    for key, pat in (("filament_mm", r"filament used \[mm\]"), ("filament_cm3", r"filament used \[cm3\]"), ("filament_g", r"total filament used \[g\]")):
        m = re.search(rf"^; {pat} = ([0-9.]+)", gcode, re.M)
        if m:
            out[key] = float(m.group(1))
    return out


def slice_with_prusaslicer(
    pm: PrintMesh,
    printer: dict,
    material: dict,
    executable: str = "prusa-slicer",
    handoff: dict | None = None,
    timeout_s: float | None = None,
) -> dict:
    """Slice with PrusaSlicer (its defaults, the printer's layer height) in a temporary folder; its figures, or ``error``.

    ``handoff``: PrusaSlicer settings (:func:`fabkit.io.slicer_config.handoff_settings`);
    the model is then handed over as a 3MF carrying them (supports on), not as an STL.

    Returns
    -------
    dict
        ``ok`` (bool), the figures of :func:`parse_gcode_figures`, and
        ``error`` (the slicer's last lines) when it refused.
    """
    from fabkit.io.stl import write_stl
    from fabkit.io.threemf import write_threemf

    timeout_s = SLICER_TIMEOUT_S if timeout_s is None else timeout_s
    exe = shutil.which(executable)
    if exe is None:
        return {"ok": False, "error": f"{executable} is not on PATH"}
    with tempfile.TemporaryDirectory(prefix="fabkit-slice-") as tmp:
        out = Path(tmp) / "out.gcode"
        if handoff is None:
            model = Path(tmp) / "model.stl"
            write_stl(model, pm.vertices, pm.faces)
        else:
            model = Path(tmp) / "model.3mf"
            write_threemf(model, pm.vertices, pm.faces, slicer_config=handoff)
        bx, by, _ = printer["bed_mm"]
        cmd = [
            exe, "--export-gcode", "--output", str(out),
            "--layer-height", f"{printer['layer_mm']:g}",
            "--first-layer-height", f"{max(printer['layer_mm'], 0.2 if printer['profile'] == 'fdm' else printer['layer_mm']):g}",
            "--nozzle-diameter", f"{printer['nozzle_mm']:g}",
            "--bed-shape", f"0x0,{bx:g}x0,{bx:g}x{by:g},0x{by:g}",
            "--center", f"{bx / 2:g},{by / 2:g}",
            "--filament-density", f"{material['density_g_cm3']:g}",
        ]
        if material.get("filament_mm"):
            cmd += ["--filament-diameter", f"{material['filament_mm']:g}"]
        cmd.append(str(model))
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, encoding="utf-8", errors="replace", timeout=timeout_s, cwd=tmp)
        except subprocess.TimeoutExpired:
            return {"ok": False, "timed_out": True, "error": f"prusa-slicer took longer than {timeout_s:g} s"}
        slice_s = round(time.perf_counter() - t0, 1)
        if proc.returncode != 0 or not out.exists():
            lines = [ln for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip() and "[trace]" not in ln and "[debug]" not in ln]
            return {"ok": False, "error": " / ".join(lines[-3:]) or f"exit code {proc.returncode}"}
        figures = parse_gcode_figures(out.read_text(errors="replace"))
    return {"ok": True, "slice_s": slice_s, **figures}


def _estimate(pm: PrintMesh, printer: dict, material: dict, region_layers: int | None, layers: np.ndarray | None = None) -> dict:
    height = float(pm.bounds[1, 2] - pm.bounds[0, 2])
    if layers is not None:
        skin = skin_per_layer(pm, len(layers), printer["layer_mm"])
    else:
        skin = float((pm.face_areas * np.abs(pm.face_normals[:, 2])).sum())
    return estimate_print(abs(pm.signed_volume), float(pm.face_areas.sum()), height, printer, material, region_layers, layers, skin)


def check_material(pm: PrintMesh, printer: dict, material: dict, region_layers: int | None = None, layers: np.ndarray | None = None) -> Finding:
    """Volume, mass, filament and time (fabkit's estimate at the printer's layer height); passes (a figure, not a limit) for a closed solid.

    ``layers`` is the island check's table of the sliced layers (``marks["layers"]``).
    """
    if not pm.is_closed or pm.signed_volume <= 0:
        return not_checked("material", "the mesh is not a closed solid, so it has no volume (see the solid check)", "g")
    est = _estimate(pm, printer, material, region_layers, layers)
    fil = f", {est['filament_m']:.2f} m of {material['filament_mm']:g} mm filament" if est["filament_m"] is not None else ""
    msg = (
        f"volume {est['volume_mm3'] / 1000:.2f} cm^3, {est['mass_g']:.1f} g {material['name'].upper()} printed{fil}, "
        f"{est['layers']} layers of {est['layer_mm']:.2f} mm, about {fmt_duration(est['time_s'])} (fabkit estimate)"
    )
    return Finding(make_entry("material", "pass", est["mass_g"], None, "g", msg, estimate=est))


def check_slicer(
    pm: PrintMesh,
    printer: dict,
    material: dict,
    region_layers: int | None = None,
    layers: np.ndarray | None = None,
    handoff: dict | None = None,
) -> Finding:
    """PrusaSlicer's own time and filament at the printer's layer height; fails when it refuses the model, warns when it runs out of time (FDM profiles only).

    ``layers`` is the island check's table of the sliced layers (``marks["layers"]``).
    ``handoff``: the settings of ``support.supports: slicer``'s 3MF; PrusaSlicer
    then slices that 3MF, its own supports on, and the figures include them.
    """
    if printer["profile"] != "fdm":
        return not_checked("slicer", f"the PrusaSlicer comparison slices FDM prints; the profile is {printer['profile']!r}", "s")
    res = slice_with_prusaslicer(pm, printer, material, handoff=handoff)
    at = f"at {printer['layer_mm']:.2f} mm layers"
    if res.get("timed_out"):
        return Finding(make_entry("slicer", "warn", None, None, "s", _slow_to_slice(pm, layers), slicer=res, hint=_slow_hint(pm)))
    if not res["ok"]:
        return Finding(make_entry("slicer", "fail", None, None, "s", f"prusa-slicer refused the model: {res['error']}", slicer=res))
    est = _estimate(pm, printer, material, region_layers, layers)
    parts = []
    if "time_s" in res:
        parts.append(f"{fmt_duration(res['time_s'])} (fabkit estimate {fmt_duration(est['time_s'])})")
    if "filament_mm" in res:
        parts.append(f"{res['filament_mm'] / 1000:.2f} m filament")
    if "filament_g" in res:
        parts.append(f"{res['filament_g']:.1f} g")
    if handoff is not None:
        parts.append(f"its own supports on {res.get('support_layers', 0)} layers (the 3MF's settings)")
    msg = f"PrusaSlicer {at}: " + (", ".join(parts) if parts else "sliced (no figures in the G-code)")
    return Finding(make_entry("slicer", "pass", res.get("time_s"), None, "s", msg, slicer=res, layer_mm=printer["layer_mm"]))


def _slow_hint(pm: PrintMesh) -> str:
    """What helps a print that the slicer could not finish: fewer support branches, or the slicer's cheaper perimeters."""
    cheaper = "in PrusaSlicer, --no-overhangs --no-extra-perimeters slice the same filament many times faster"
    if pm.strut_faces is not None and len(pm.strut_faces):
        return f"raise support.spacing_mm (fewer support tips, so fewer branches in every layer); {cheaper}"
    return cheaper


def _slow_to_slice(pm: PrintMesh, layers: np.ndarray | None) -> str:
    """What a slicer timeout says about the print: its regions per layer, and whose they are."""
    msg = f"PrusaSlicer did not finish slicing within {SLICER_TIMEOUT_S} s"
    if layers is not None and len(layers):
        regions = np.asarray(layers, dtype=np.float64)[:, 0]
        whose = " (most of them the supports' branches)" if pm.strut_faces is not None and len(pm.strut_faces) else ""
        msg += (
            f": the print has up to {regions.max():.0f} separate regions in a layer, {regions.mean():.0f} on average{whose}, "
            "and the slicer's perimeter and overhang work on each of them in every layer is what takes the time; "
            "expect a slow slice in your slicer too (fewer, thicker supports slice faster)"
        )
    return msg + ". It gives no estimate; the material check's estimate stands"
