# Diverging geodesics: five ribbons that start parallel, perpendicular to one geodesic, and spread apart exponentially
name: geodesics
surface: {kind: geodesics, count: 5, spacing: 0.8, ribbon_width: 0.4, length: 3.5, edge_length: 0.08}
embed:   {seed: 0}
thicken: {size_mm: 120, thickness_mm: 1.6}
support: {base: plate}
