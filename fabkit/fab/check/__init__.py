"""The check stage's implementation: self-intersections of the embedded surface
(:mod:`~fabkit.fab.check.surface`) and its clearance at print scale
(:mod:`~fabkit.fab.check.clearance`)."""
