# The hyperbolic soccer ball: hexagons and heptagons (the truncated order-7 triangular tiling), four layers deep
name: soccer-hyperbolic
surface: {kind: tiling, pattern: soccer, depth: 4}
embed:   {seed: 2}
thicken: {size_mm: 110, thickness_mm: 1.6}
support: {base: pedestal}
