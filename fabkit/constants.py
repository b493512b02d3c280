"""Numeric tolerances and printer profiles, in one place: every module reads :data:`TOL`."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    #: relative residual below which an edge counts as matched (embed default stop)
    residual_rms: float = 1e-3
    residual_max: float = 2e-2
    #: default face budget of a recipe's intrinsic mesh, checked before meshing
    face_budget: int = 2_000_000
    #: vertices closer than this (mm) are merged when welding a solid; a face of less area is degenerate
    weld_mm: float = 1e-5
    #: edges shorter than this (mm) are merged after a boolean union (sweeps, supports)
    clean_mm: float = 1e-4
    #: outline vertices closer than this (mm) are merged after a polygon offset (Clipper's offsets
    #: leave near-duplicates that would weld together in a float32 STL): the base plate
    outline_clean_mm: float = 1e-3
    #: rays cast inward from random surface points to measure a wall
    wall_samples: int = 2000
    #: a wall's rays stop at this many wall thicknesses (a wall is measured, not the model across)
    wall_ray_reach: float = 5.0
    #: a swept ridge or strut runs on past its ends by this fraction of its width ...
    sweep_extend: float = 0.125
    #: ... narrowing to this, so that where three meet each end stays inside the other two
    sweep_taper: float = 0.9

    @property
    def sliver_mm(self) -> float:
        """What a union must leave no edge shorter nor face thinner than (mm): ten times the weld
        tolerance that the degenerate check uses."""
        return 10 * self.weld_mm

    @property
    def repair_mm(self) -> float:
        """Edges shorter and faces thinner than this (mm) are repaired after a sweep's union: a
        micrometre, far below print resolution, and ten times ``sliver_mm``, so that the darts (a thin
        triangle with one short edge) a later repair would try to flip are collapsed."""
        return 100 * self.weld_mm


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
