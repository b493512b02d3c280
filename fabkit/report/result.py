"""The result of one printability check.

Every check returns a :class:`Finding`: the JSON-able ``entry`` that goes into
report.json (``name``, ``status``, ``value``, ``limit``, ``unit``,
``message``) and ``marks``, arrays the renders colour in (faces, points).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

STATUSES = ("pass", "warn", "fail")


@dataclass
class Finding:
    entry: dict[str, Any]
    marks: dict[str, Any] = field(default_factory=dict)


def make_entry(name: str, status: str, value: Any, limit: Any, unit: str, message: str, **extra: Any) -> dict[str, Any]:
    """A check entry; ``extra`` keys (figures, locations) are kept beside the six standard ones.

    Parameters
    ----------
    name : str
        The check's name (``solid``, ``thickness``, ...).
    status : {"pass", "warn", "fail"}
    value, limit
        The measured figure and the figure it is compared with (None when the
        check has no single figure).
    unit : str
        Unit of ``value`` and ``limit`` (``mm``, ``mm^2``, ``count``, ...).
    message : str
        One sentence with values, units and where (coordinates in mm, layer heights).
    """
    if status not in STATUSES:
        raise ValueError(f"check {name}: status {status!r} is not one of {STATUSES}")
    return {
        "name": name,
        "status": status,
        "value": _plain(value),
        "limit": _plain(limit),
        "unit": unit,
        "message": message,
        **{k: _plain(v) for k, v in extra.items()},
    }


def not_checked(name: str, reason: str, unit: str = "") -> Finding:
    """A check that could not run on this mesh: it warns and says why."""
    return Finding(make_entry(name, "warn", None, None, unit, f"not checked: {reason}"))


def _plain(value: Any) -> Any:
    """numpy scalars and arrays to plain Python (report.json is JSON)."""
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value
