"""Material and print time: fabkit's own estimate, and PrusaSlicer's figures when asked.

The estimate (:func:`estimate_print`) is a small model, fitted to PrusaSlicer
2.5's own estimates with its default settings (3 perimeters, 3 top/bottom
layers, 20 % infill, 0.2 mm layers) on eight prints: a cube, a tube, a slab,
a cylinder, a dome shell, 25 and 100 thin posts, and a hyperbolic disk on 112
struts. It lands within 16 % of the slicer's time on seven of them (100
posts: 40 % under) and within 20 % of its filament:

* FDM: the extruded volume is a shell of depth ``3 x 1.125 x nozzle`` (three
  perimeters) under the whole surface, capped at the solid volume, plus 20 %
  of the rest; time = extruded volume / (50 mm/s x 1.125 nozzle x layer)
  + 2 s per layer (layer change) + 0.3 s per region per layer (travel,
  retraction, slow small perimeters: a layer through 100 struts costs 30 s);
  filament length = extruded volume / filament cross-section.
* Resin: the solid volume cures (no infill); time = 8 s per layer
  (2.5 s exposure, 5.5 s peel and settle).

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

#: Shape of the estimate (see the module docstring).
PERIMETERS = 3
EXTRUSION_WIDTH_PER_NOZZLE = 1.125
INFILL = 0.20
SPEED_MM_S = 50.0
LAYER_OVERHEAD_S = 2.0
REGION_OVERHEAD_S = 0.3
RESIN_LAYER_S = 8.0

SLICER_TIMEOUT_S = 600

#: PrusaSlicer's G-code comment before support extrusions (``... interface`` too).
SUPPORT_TYPE = ";TYPE:Support material"


def estimate_print(
    volume_mm3: float, area_mm2: float, height_mm: float, printer: dict, material: dict, region_layers: int | None = None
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
        them); one per layer when not given.

    Returns
    -------
    dict
        ``volume_mm3``, ``printed_mm3`` (what is deposited or cured),
        ``mass_g``, ``filament_m`` (None for resin), ``layers``,
        ``region_layers``, ``time_s``.
    """
    layers = int(np.ceil(height_mm / printer["layer_mm"])) if height_mm > 0 else 0
    if printer["profile"] == "resin":
        printed = volume_mm3
        time_s = layers * RESIN_LAYER_S
    else:
        width = EXTRUSION_WIDTH_PER_NOZZLE * printer["nozzle_mm"]
        shell = min(volume_mm3, area_mm2 * PERIMETERS * width)
        printed = shell + INFILL * max(0.0, volume_mm3 - shell)
        flow = SPEED_MM_S * width * printer["layer_mm"]  # mm^3/s
        regions = layers if region_layers is None else max(int(region_layers), layers)
        time_s = printed / flow + layers * LAYER_OVERHEAD_S + regions * REGION_OVERHEAD_S
    d = material.get("filament_mm")
    filament_m = printed / (np.pi * (d / 2) ** 2) / 1000.0 if d else None
    return {
        "volume_mm3": float(volume_mm3),
        "printed_mm3": float(printed),
        "mass_g": float(printed / 1000.0 * material["density_g_cm3"]),
        "filament_m": None if filament_m is None else float(filament_m),
        "layers": layers,
        "region_layers": region_layers,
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
    pm: PrintMesh, printer: dict, material: dict, executable: str = "prusa-slicer", handoff: dict | None = None
) -> dict:
    """Slice with PrusaSlicer in a temporary folder; its figures, or ``error``.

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
            proc = subprocess.run(cmd, capture_output=True, encoding="utf-8", errors="replace", timeout=SLICER_TIMEOUT_S, cwd=tmp)
        except subprocess.TimeoutExpired:
            return {"ok": False, "timed_out": True, "error": f"prusa-slicer took longer than {SLICER_TIMEOUT_S} s"}
        slice_s = round(time.perf_counter() - t0, 1)
        if proc.returncode != 0 or not out.exists():
            lines = [ln for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip() and "[trace]" not in ln and "[debug]" not in ln]
            return {"ok": False, "error": " / ".join(lines[-3:]) or f"exit code {proc.returncode}"}
        figures = parse_gcode_figures(out.read_text(errors="replace"))
    return {"ok": True, "slice_s": slice_s, **figures}


def _estimate(pm: PrintMesh, printer: dict, material: dict, region_layers: int | None) -> dict:
    height = float(pm.bounds[1, 2] - pm.bounds[0, 2])
    return estimate_print(abs(pm.signed_volume), float(pm.face_areas.sum()), height, printer, material, region_layers)


def check_material(pm: PrintMesh, printer: dict, material: dict, region_layers: int | None = None) -> Finding:
    """Volume, mass, filament and time (fabkit's estimate); passes (a figure, not a limit) for a closed solid."""
    if not pm.is_closed or pm.signed_volume <= 0:
        return not_checked("material", "the mesh is not a closed solid, so it has no volume (see the solid check)", "g")
    est = _estimate(pm, printer, material, region_layers)
    fil = f", {est['filament_m']:.2f} m of {material['filament_mm']:g} mm filament" if est["filament_m"] is not None else ""
    msg = (
        f"volume {est['volume_mm3'] / 1000:.2f} cm^3, {est['mass_g']:.1f} g {material['name'].upper()} printed{fil}, "
        f"{est['layers']} layers, about {fmt_duration(est['time_s'])} (fabkit estimate)"
    )
    return Finding(make_entry("material", "pass", est["mass_g"], None, "g", msg, estimate=est))


def check_slicer(
    pm: PrintMesh, printer: dict, material: dict, region_layers: int | None = None, handoff: dict | None = None
) -> Finding:
    """PrusaSlicer's own time and filament; fails when it refuses the model, warns when it runs out of time (FDM profiles only).

    ``handoff``: the settings of ``support.supports: slicer``'s 3MF; PrusaSlicer
    then slices that 3MF, its own supports on, and the figures include them.
    """
    if printer["profile"] != "fdm":
        return not_checked("slicer", f"the PrusaSlicer comparison slices FDM prints; the profile is {printer['profile']!r}", "s")
    res = slice_with_prusaslicer(pm, printer, material, handoff=handoff)
    if res.get("timed_out"):
        # slow slicing (a large organic print on a small machine) says nothing against the print
        msg = f"PrusaSlicer did not finish within {SLICER_TIMEOUT_S} s, so it gives no estimate; the material check's estimate stands"
        return Finding(make_entry("slicer", "warn", None, None, "s", msg, slicer=res))
    if not res["ok"]:
        return Finding(make_entry("slicer", "fail", None, None, "s", f"prusa-slicer refused the model: {res['error']}", slicer=res))
    est = _estimate(pm, printer, material, region_layers)
    parts = []
    if "time_s" in res:
        parts.append(f"{fmt_duration(res['time_s'])} (fabkit estimate {fmt_duration(est['time_s'])})")
    if "filament_mm" in res:
        parts.append(f"{res['filament_mm'] / 1000:.2f} m filament")
    if "filament_g" in res:
        parts.append(f"{res['filament_g']:.1f} g")
    if handoff is not None:
        parts.append(f"its own supports on {res.get('support_layers', 0)} layers (the 3MF's settings)")
    msg = "PrusaSlicer: " + (", ".join(parts) if parts else "sliced (no figures in the G-code)")
    return Finding(make_entry("slicer", "pass", res.get("time_s"), None, "s", msg, slicer=res))
