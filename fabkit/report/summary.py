"""The short terminal summary of a report: one row per check, the verdict last.

:func:`summary_rows` gives plain tuples (tested, and usable without rich);
:func:`summary_table` builds the rich Table; :func:`print_summary` prints it.
"""

from __future__ import annotations

from typing import Any

#: rich styles of the statuses.
STYLE = {"pass": "green", "warn": "yellow", "fail": "bold red"}


#: Units printed after a value; other units (``count``, ``bodies``, ...) are plain counts.
_SHOWN_UNITS = ("mm", "mm^2", "mm^3", "g", "deg")


def fmt_value(value: Any, unit: str = "") -> str:
    """A check's value for people: 3 significant digits, lists joined by x, durations in h/min, ratios in %."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (list, tuple)):
        return " x ".join(fmt_value(v) for v in value) + (f" {unit}" if unit in _SHOWN_UNITS else "")
    if unit == "s" and isinstance(value, (int, float)):
        from fabkit.report.checks.material import fmt_duration

        return fmt_duration(float(value))
    if unit == "relative" and isinstance(value, (int, float)):
        return f"{100 * value:.3g} %"
    if isinstance(value, float):
        text = f"{value:.3g}" if abs(value) < 1e4 else f"{value:.0f}"
    else:
        text = str(value)
    return f"{text} {unit}" if unit in _SHOWN_UNITS else text


def verdict(report: dict) -> str:
    """One line: ``printable`` / ``not printable: fails a, b``, the warnings counted, what the supports cost and the slicer's result.

    ``printable (1 warning: overhang); supports: 31 % of the material, 311 tips
    (41 on the model); PrusaSlicer 3 h 38 min, sliced in 29 s``.
    """
    checks = report.get("checks", [])
    fails = [c["name"] for c in checks if c.get("status") == "fail"]
    warns = [c["name"] for c in checks if c.get("status") == "warn"]
    ok = report.get("ok", not fails)
    head = "printable" if ok and not fails else "not printable: fails " + ", ".join(fails)
    if warns:
        head += f" ({len(warns)} warning{'s' if len(warns) > 1 else ''}: {', '.join(warns)})"
    return "; ".join([head, *_support_phrase(report.get("support") or {}, report), *_slicer_phrase(report)])


def _support_phrase(support: dict, report: dict | None = None) -> list[str]:
    """What the supports cost: their share of the print's volume, their tips, those standing on the model; or who adds them."""
    if support.get("supports_kind") == "slicer":
        handoff = ((report or {}).get("validate") or {}).get("handoff")
        if handoff:
            s = handoff["settings"]
            return [
                f"supports left to the slicer: the 3MF switches PrusaSlicer's on ({s['support_material_style']}, "
                f"threshold {s['support_material_threshold']} deg from horizontal, layer {s['layer_height']} mm); "
                "the STL carries no settings, switch them on by hand"
            ]
        return ["supports left to the slicer: switch them on there"]
    n = support.get("supports")
    if not n:
        return []
    share = support.get("support_share")
    on_model = (support.get("supports_landing") or {}).get("model", 0)
    cost = f"{100 * share:.0f} % of the material, " if share is not None else ""
    return [f"supports: {cost}{n} tips ({on_model} on the model)"]


def _slicer_phrase(report: dict) -> list[str]:
    """PrusaSlicer's time and how long slicing took, where validate sliced; or that it did not finish."""
    by = {c.get("name"): c for c in report.get("checks", [])}
    sl = (by.get("slicer") or {}).get("slicer") or {}
    if not sl:
        return []
    from fabkit.report.checks.material import fmt_duration

    if sl.get("time_s") is not None:
        took = f", sliced in {sl['slice_s']:.0f} s" if sl.get("slice_s") is not None else ""
        own = " with its own supports" if (report.get("validate") or {}).get("handoff") else ""
        return [f"PrusaSlicer {fmt_duration(sl['time_s'])}{own}{took}"]
    if sl.get("timed_out"):
        return [f"PrusaSlicer did not finish slicing ({sl.get('error', 'out of time')})"]
    return []


def key_figures(report: dict) -> str:
    """One line a maker wants first: size, material, time (fabkit's and the slicer's when there)."""
    by = {c.get("name"): c for c in report.get("checks", [])}
    parts = []
    fit = by.get("fit")
    if fit and isinstance(fit.get("value"), list):
        parts.append(fmt_value(fit["value"], "mm"))
    est = (by.get("material") or {}).get("estimate")
    if est:
        from fabkit.report.checks.material import fmt_duration

        name = ((report.get("material") or {}).get("name") or (report.get("validate") or {}).get("material", {}).get("name") or "")
        parts.append(f"{est['mass_g']:.1f} g {name.upper()}".rstrip())
        if est.get("filament_m") is not None:
            parts.append(f"{est['filament_m']:.1f} m filament")
        at = f" at {est['layer_mm']:.2f} mm layers" if est.get("layer_mm") else ""
        parts.append(f"about {fmt_duration(est['time_s'])}{at}")
    sl = (by.get("slicer") or {}).get("slicer") or {}
    if sl.get("time_s") is not None:
        from fabkit.report.checks.material import fmt_duration

        parts.append(f"PrusaSlicer {fmt_duration(sl['time_s'])}")
    return " · ".join(parts)


def summary_rows(report: dict) -> list[tuple[str, str, str, str]]:
    """``(status, check, value, message)`` per check, in report order; a hint follows the message."""
    rows = []
    for c in report.get("checks", []):
        message = c.get("message", "")
        if c.get("hint"):
            message += f" (hint: {c['hint']})"
        rows.append((c.get("status", "?"), c.get("name", "?"), fmt_value(c.get("value"), c.get("unit", "")), message))
    return rows


def summary_table(report: dict, max_message: int = 160):
    """A rich Table of the checks, titled with the verdict."""
    from rich.table import Table
    from rich.text import Text

    ok = report.get("ok", False)
    title = Text(verdict(report), style="bold green" if ok else "bold red")
    table = Table(title=title, title_justify="left", caption=key_figures(report) or None, caption_justify="left",
                  show_edge=False, pad_edge=False, expand=False)
    table.add_column("", no_wrap=True)
    table.add_column("check", no_wrap=True)
    table.add_column("value", justify="right", no_wrap=True)
    table.add_column("where / why", overflow="fold")
    for status, name, value, message in summary_rows(report):
        msg = message if len(message) <= max_message else message[: max_message - 1] + "…"
        table.add_row(Text(status, style=STYLE.get(status, "")), name, value, msg)
    return table


def print_summary(console, report: dict) -> None:
    """Print the summary table on a rich Console."""
    console.print(summary_table(report))
