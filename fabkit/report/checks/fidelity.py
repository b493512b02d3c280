"""Surface fidelity of a print made from a recipe: how well the embedding keeps the intrinsic lengths.

The embed stage's relative edge-length residual (|x_i - x_j| - l_ij) / l_ij,
rms and max over the mesh edges, against ``TOL.residual_rms`` and
``TOL.residual_max``; and the print scale (mm per hyperbolic unit) the
thicken stage used. Above the tolerances warns: the print still prints, but
its lengths are off by that much.
"""

from __future__ import annotations

import numpy as np

from fabkit.constants import TOL
from fabkit.report.result import Finding, make_entry


def edge_residuals(residual: np.ndarray, spring_kind: np.ndarray | None) -> np.ndarray:
    """(e,) float64: the residuals of the EDGE springs (all of them if kinds are unknown)."""
    from fabkit.mesh import EDGE

    r = np.asarray(residual, dtype=np.float64)
    if spring_kind is None or len(spring_kind) != len(r):
        return r
    return r[np.asarray(spring_kind) == EDGE]


def check_fidelity(embed_info: dict, residual_edges: np.ndarray | None, scale_mm: float | None, mean_edge: float | None = None) -> Finding:
    """Edge-length residual rms/max and the mm scale.

    Parameters
    ----------
    embed_info : dict
        The embed artifact's info (``residual_rms``, ``residual_max``).
    residual_edges : (e,) float64 or None
        Relative residuals of the mesh edges; used when the info lacks the figures.
    scale_mm : float or None
        mm per hyperbolic unit (thicken's ``scale_mm``).
    mean_edge : float or None, hyperbolic units
        Mean target edge length, to say the rms error in mm.
    """
    rms = embed_info.get("residual_rms")
    mx = embed_info.get("residual_max")
    if residual_edges is not None and len(residual_edges):
        a = np.abs(residual_edges)
        rms = float(np.sqrt(np.mean(a**2))) if rms is None else float(rms)
        mx = float(a.max()) if mx is None else float(mx)
    if rms is None or mx is None:
        return Finding(make_entry("fidelity", "warn", None, TOL.residual_rms, "relative", "not checked: the embedding has no residual figures"))
    scale = f"; 1 unit = {scale_mm:.2f} mm" if scale_mm else ""
    mm = f" (about {rms * mean_edge * scale_mm:.3f} mm per edge)" if scale_mm and mean_edge else ""
    msg = f"edge lengths off by {100 * rms:.3f}% rms{mm}, {100 * mx:.2f}% at most{scale}"
    status = "pass" if (rms <= TOL.residual_rms and mx <= TOL.residual_max) else "warn"
    if status == "warn":
        msg += f" (tolerance {100 * TOL.residual_rms:.2f}% rms, {100 * TOL.residual_max:.1f}% max)"
    extra = dict(residual_rms=float(rms), residual_max=float(mx), scale_mm=None if scale_mm is None else float(scale_mm))
    return Finding(make_entry("fidelity", status, float(rms), TOL.residual_rms, "relative", msg, **extra))
