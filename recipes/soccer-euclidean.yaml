# The soccer pattern in the Euclidean plane: hexagons alone, lying flat
name: soccer-euclidean
surface: {kind: tiling, pattern: soccer, curvature: 0}
embed:   {seed: 0}
thicken: {size_mm: 110, thickness_mm: 1.6, emboss_sides: outer}   # lying on the bed: ridges on the top face only
support: {base: none}
