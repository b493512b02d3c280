"""Numeric tolerances and printer profiles, in one place."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    #: relative residual below which an edge counts as matched (embed default stop)
    residual_rms: float = 1e-3
    residual_max: float = 2e-2
    #: default face budget of a recipe's intrinsic mesh, checked before meshing
    face_budget: int = 2_000_000
    #: vertices closer than this (mm) are merged when welding a solid
    weld_mm: float = 1e-5


TOL = Tolerances()


#: Printer profiles: every value may be overridden in ``validate.printer``.
PRINTER_PROFILES: dict[str, dict] = {
    "fdm": {
        "bed_mm": [250.0, 210.0, 210.0],
        "nozzle_mm": 0.4,
        "layer_mm": 0.2,
        "min_wall_mm": 0.8,
        "overhang_deg": 45.0,
    },
    "resin": {
        "bed_mm": [130.0, 80.0, 160.0],
        "nozzle_mm": 0.05,
        "layer_mm": 0.05,
        "min_wall_mm": 0.4,
        "overhang_deg": 30.0,
    },
}

#: Material densities, g/cm^3, and filament diameter, mm.
MATERIALS: dict[str, dict] = {
    "pla": {"density_g_cm3": 1.24, "filament_mm": 1.75},
    "petg": {"density_g_cm3": 1.27, "filament_mm": 1.75},
    "abs": {"density_g_cm3": 1.04, "filament_mm": 1.75},
    "resin": {"density_g_cm3": 1.10, "filament_mm": None},
}
