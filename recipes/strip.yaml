# The sea slug: every point within 1 of a geodesic segment of length 8; its edges are cosh(1) = 1.54 times longer than the core
name: strip
surface: {kind: strip, length: 8, width: 1.0, edge_length: 0.1}
embed:   {seed: 0}
thicken: {size_mm: 120, thickness_mm: 1.6}
support: {base: plate}
