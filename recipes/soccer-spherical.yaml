# The soccer ball of the sphere: the truncated icosahedron, 12 pentagons and 20 hexagons
name: soccer-spherical
surface: {kind: tiling, pattern: soccer, curvature: 1}
embed:   {seed: 0}
thicken: {size_mm: 80, thickness_mm: 1.6}
support: {base: plate}
