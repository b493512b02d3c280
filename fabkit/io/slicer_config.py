"""PrusaSlicer settings carried inside a 3MF: the hand-off of ``support.supports: slicer``.

PrusaSlicer reads a project's settings from the 3MF entry
``Metadata/Slic3r_PE.config``, one setting a line, ``; key = value``. Its
reader (``ConfigBase::load_from_gcode_string_legacy``, PrusaSlicer 2.5 and
later) walks the lines **from the last one up** and stops at the first line
that is not such a pair, and it never reads the file's first line; a line
shorter than 10 characters also stops it. So the text starts with a comment
(:data:`HEADER`) and every setting line is long enough (the keys written
here all are).

What :func:`handoff_settings` writes, and why:

* ``support_material = 1``, ``support_material_auto = 1``: supports on,
  placed by the slicer wherever it finds an overhang;
* ``support_material_style = organic``: PrusaSlicer 2.6 and later grow
  organic (tree) supports. PrusaSlicer 2.5 knows only ``grid`` and ``snug``:
  it substitutes its default, ``grid``, and says so in a notice ("The
  following configuration values were substituted"), then loads and slices
  the file (checked with PrusaSlicer 2.5.0 on the command line);
* ``support_material_threshold``: PrusaSlicer measures the steepest slope
  that prints without support from the **horizontal** plane, in whole
  degrees, 0 meaning "detect"; fabkit's ``support.overhang_deg`` is a lean
  from the **vertical**, so the threshold is ``90 - overhang_deg``, rounded
  and kept in [1, 90] (never 0, which would switch to PrusaSlicer's own
  detection);
* the printer the report was checked against, as ``validate.slicer:
  prusaslicer`` passes it on the command line: ``layer_height``,
  ``first_layer_height``, ``nozzle_diameter``, ``bed_shape``,
  ``filament_diameter``, ``filament_density``. Opened as a project, the
  file's settings go over PrusaSlicer's defaults, so these keep the print
  the one fabkit checked.

Bambu Studio and OrcaSlicer keep their settings elsewhere
(``Metadata/project_settings.config``, a whole profile): fabkit writes none,
so there the supports are switched on by hand.
"""

from __future__ import annotations

from typing import Mapping

#: Where PrusaSlicer looks for a project's settings in a 3MF.
CONFIG_PATH = "Metadata/Slic3r_PE.config"

#: The first line, which PrusaSlicer's reader never takes as a setting.
HEADER = "; settings for PrusaSlicer written by fabkit (support.supports: slicer)"

#: The support style asked for: organic from PrusaSlicer 2.6; 2.5 substitutes grid.
SUPPORT_STYLE = "organic"


def threshold_deg(overhang_deg: float) -> int:
    """PrusaSlicer's ``support_material_threshold`` (degrees from the horizontal) of fabkit's overhang limit (degrees from the vertical)."""
    return int(min(90, max(1, round(90.0 - float(overhang_deg)))))


def handoff_settings(printer: dict, material: dict, overhang_deg: float) -> dict[str, str]:
    """The settings of the hand-off 3MF, as PrusaSlicer spells them (values as text).

    Parameters
    ----------
    printer : dict
        From :func:`fabkit.report.limits.resolve_printer`: ``layer_mm``,
        ``nozzle_mm``, ``bed_mm`` (x, y, z), ``profile``; mm.
    material : dict
        From :func:`fabkit.report.limits.resolve_material`:
        ``density_g_cm3`` and, for filament, ``filament_mm``.
    overhang_deg : float, degrees from the vertical
        The support section's ``overhang_deg``.
    """
    layer = float(printer["layer_mm"])
    first = max(layer, 0.2) if printer.get("profile", "fdm") == "fdm" else layer
    bx, by, _ = (float(v) for v in printer["bed_mm"])
    out = {
        "support_material": "1",
        "support_material_auto": "1",
        "support_material_style": SUPPORT_STYLE,
        "support_material_threshold": str(threshold_deg(overhang_deg)),
        "layer_height": f"{layer:g}",
        "first_layer_height": f"{first:g}",
        "nozzle_diameter": f"{float(printer['nozzle_mm']):g}",
        "bed_shape": f"0x0,{bx:g}x0,{bx:g}x{by:g},0x{by:g}",
        "filament_density": f"{float(material['density_g_cm3']):g}",
    }
    if material.get("filament_mm"):
        out["filament_diameter"] = f"{float(material['filament_mm']):g}"
    return out


def config_text(settings: Mapping[str, str]) -> str:
    """The text of :data:`CONFIG_PATH`: :data:`HEADER`, then ``; key = value`` per setting, sorted by key."""
    lines = [HEADER]
    for key in sorted(settings):
        value = str(settings[key])
        if not key.replace("_", "").isalnum() or not key[:1].isalpha() or "\n" in value:
            raise ValueError(f"setting {key!r} = {value!r}: expected a PrusaSlicer key and a one-line value")
        lines.append(f"; {key} = {value}")
    return "\n".join(lines) + "\n"


def read_config(text: str) -> dict[str, str]:
    """The settings of a :data:`CONFIG_PATH` text, read as PrusaSlicer does: from the last line up, to the first that is not a setting."""
    lines = text.splitlines()
    out: dict[str, str] = {}
    for line in reversed(lines[1:]):
        if len(line) < 10 or not line.startswith("; ") or " = " not in line:
            break
        key, value = line[2:].split(" = ", 1)
        out.setdefault(key, value)
    return out
