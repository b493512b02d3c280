"""report.html: one self-contained page (pictures embedded as data URIs).

The page opens with the verdict, then the checks as a table coloured by
status, the pictures, and one section per stage reflecting its info
(surface, embed, check, thicken, simplify, support, print, validate), and
the recipe's settings last. Everything shown comes from the report dict, so
report.json and report.html always agree.
"""

from __future__ import annotations

import base64
import html
import json
from typing import Any

from fabkit.report.summary import fmt_value, key_figures, verdict

#: Stage sections in page order, with a one-line caption.
SECTIONS = (
    ("surface", "Surface: the intrinsic mesh"),
    ("embed", "Embed: positions in R³"),
    ("check", "Check: self-intersections and clearance"),
    ("thicken", "Thicken: the solid in mm"),
    ("simplify", "Simplify"),
    ("support", "Support: orientation, base, supports"),
    ("print", "The print"),
    ("validate", "Validate: printer and material"),
)

#: Captions of the known pictures (others are shown under their name).
CAPTIONS = {
    "residual": "The embedded surface, edges coloured by their length error (green exact, red off).",
    "poincare": "The same mesh in the Poincaré disk (or its model), edges coloured the same way.",
    "print": "The print from three sides.",
    "islands": "Where each island starts: the layer and its height.",
    "colours": "The print in the colours of its regions, as the 3MF paints them for a multi-material printer: one extruder per region; the base and the supports print with extruder 1.",
}

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;margin:2em auto;max-width:70em;color:#222;padding:0 1em}
h1{margin-bottom:.2em}.sub{color:#666;margin-top:0}
.verdict{font-size:1.3em;font-weight:600;padding:.6em 1em;border-radius:.4em;margin:1em 0}
.verdict.ok{background:#e3f5e1;color:#1b5e20;border:1px solid #81c784}
.verdict.bad{background:#fde4e4;color:#8e1b1b;border:1px solid #e57373}
table{border-collapse:collapse;margin:.5em 0 1.5em 0}
th,td{border-bottom:1px solid #ddd;padding:.3em .7em;text-align:left;vertical-align:top}
th{background:#f4f4f4}
td.num{text-align:right;white-space:nowrap;font-variant-numeric:tabular-nums}
tr.pass td.status{background:#c8e6c9;color:#1b5e20;font-weight:600}
tr.warn td.status{background:#fff3c4;color:#7a5b00;font-weight:600}
tr.fail td.status{background:#ffcdd2;color:#8e1b1b;font-weight:600}
figure{margin:1em 0;display:inline-block;vertical-align:top;max-width:100%}
figure img{max-width:100%;border:1px solid #ddd}
figcaption{color:#555;font-size:.9em;max-width:50em}
table.info td:first-child{color:#555;white-space:nowrap}
pre{background:#f7f7f7;padding:.8em;overflow:auto;font-size:.85em}
footer{color:#888;font-size:.85em;margin-top:3em}
.hint{color:#555;font-style:italic}
.figures{font-size:1.1em;color:#333}
summary{cursor:pointer}summary h3{display:inline}
"""


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _flatten(info: dict, prefix: str = "", depth: int = 0) -> list[tuple[str, Any]]:
    """``(dotted key, value)`` pairs of a nested info dict; long lists are shortened."""
    rows: list[tuple[str, Any]] = []
    for key in sorted(info, key=str):
        value = info[key]
        name = f"{prefix}{key}"
        if isinstance(value, dict) and depth < 2:
            rows.extend(_flatten(value, f"{name}.", depth + 1))
        else:
            rows.append((name, value))
    return rows


def _show(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (list, tuple)):
        if len(value) > 8:
            head = ", ".join(_show(v) for v in value[:6])
            return f"[{head}, … ({len(value)} items)]"
        return "[" + ", ".join(_show(v) for v in value) + "]"
    if isinstance(value, dict):
        text = json.dumps(value, default=str)
        return text if len(text) < 300 else text[:297] + "…"
    return str(value)


def _checks_table(checks: list[dict]) -> str:
    rows = [
        "<table class='checks'><thead><tr><th>status</th><th>check</th><th>value</th><th>limit</th><th>where / why</th></tr></thead><tbody>"
    ]
    for c in checks:
        status = c.get("status", "?")
        unit = c.get("unit", "")
        rows.append(
            f"<tr class='{_e(status)}'><td class='status'>{_e(status)}</td><td>{_e(c.get('name', ''))}</td>"
            f"<td class='num'>{_e(fmt_value(c.get('value'), unit))}</td><td class='num'>{_e(fmt_value(c.get('limit'), unit))}</td>"
            f"<td>{_e(c.get('message', ''))}"
            + (f"<br><span class='hint'>hint: {_e(c['hint'])}</span>" if c.get("hint") else "")
            + "</td></tr>"
        )
    rows.append("</tbody></table>")
    return "\n".join(rows)


#: How the print views mark each thing the legend may name.
MARKINGS = {
    "supports": "supports pale blue",
    "overhang": "overhangs with nothing below red",
    "thin wall": "thin walls orange",
    "crossing faces": "crossing faces purple",
    "island start": "island starts magenta",
}


def _figures(images: dict[str, bytes], legend: list[str] | None = None) -> str:
    order = [k for k in CAPTIONS if k in images] + sorted(k for k in images if k not in CAPTIONS)
    out = []
    for name in order:
        caption = CAPTIONS.get(name, name)
        if name == "print":  # name only the markings the picture has
            marked = [MARKINGS[m] for m in (legend or []) if m in MARKINGS]
            caption += (" Marked: " + ", ".join(marked) + ".") if marked else " Nothing is marked: no overhang, thin wall, crossing or island start was found."
        out.append(
            f"<figure id='fig-{_e(name)}'><img alt='{_e(name)}' src='{_data_uri(images[name])}'>"
            f"<figcaption>{_e(caption)}</figcaption></figure>"
        )
    return "\n".join(out)


def _info_table(info: dict) -> str:
    rows = _flatten(info)
    if not rows:
        return "<p class='sub'>(no figures)</p>"
    body = "".join(f"<tr><td>{_e(k)}</td><td>{_e(_show(v))}</td></tr>" for k, v in rows)
    return f"<table class='info'><tbody>{body}</tbody></table>"


def render_html(report: dict, images: dict[str, bytes]) -> str:
    """The report as one self-contained HTML page.

    Parameters
    ----------
    report : dict
        report.json's content: ``checks`` and ``ok``, and for a recipe's print
        the stage sections (``surface``, ``embed``, ``check``, ``thicken``,
        ``simplify``, ``support``, ``print``, ``validate``) and ``recipe``.
        A report from :func:`fabkit.checkfile.check_file` (``file``,
        ``mesh``, ``printer``, ``material``) works too.
    images : dict
        Picture name (``residual``, ``disk``, ``print``, ``islands``, ...) ->
        PNG bytes, embedded as base64 data URIs.

    Returns
    -------
    str
        The page.
    """
    recipe = report.get("recipe") or {}
    title = recipe.get("name") or report.get("file") or "print"
    ok = bool(report.get("ok"))
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>fabkit report: {_e(title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{_e(title)}</h1>",
    ]
    if recipe.get("file"):
        parts.append(f"<p class='sub'>recipe {_e(recipe['file'])}</p>")
    parts.append(f"<div class='verdict {'ok' if ok else 'bad'}' id='verdict'>{'✔' if ok else '✘'} {_e(verdict(report))}</div>")
    figures = key_figures(report)
    if figures:
        parts.append(f"<p class='figures' id='figures'>{_e(figures)}</p>")
    parts.append("<h2>Checks</h2>")
    parts.append(_checks_table(report.get("checks", [])))
    if images:
        parts.append("<h2>Pictures</h2>")
        parts.append(_figures(images, (report.get("validate") or {}).get("print_legend")))
    shown = False
    for key, caption in SECTIONS:
        if isinstance(report.get(key), dict):
            if not shown:
                parts.append("<h2>Stages</h2>")
                shown = True
            opened = " open" if key in ("print", "validate") else ""
            parts.append(
                f"<section id='stage-{_e(key)}'><details{opened}><summary><h3>{_e(caption)}</h3></summary>"
                f"{_info_table(report[key])}</details></section>"
            )
    for key in ("mesh", "printer", "material"):
        if isinstance(report.get(key), dict):
            parts.append(f"<section id='{_e(key)}'><h3>{_e(key.capitalize())}</h3>{_info_table(report[key])}</section>")
    if recipe.get("settings") is not None:
        settings = json.dumps(recipe["settings"], indent=2, sort_keys=True, default=str)
        parts.append(f"<h2>Recipe</h2><pre>{_e(settings)}</pre>")
    version = report.get("fabkit_version")
    parts.append(f"<footer>made by fabkit{' ' + _e(version) if version else ''}</footer></body></html>")
    return "\n".join(parts)
