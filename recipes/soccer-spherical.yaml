# The soccer ball of the sphere, upper half: a pentagon and its neighbours out to the equator (the truncated icosahedron's pattern; area 2 pi exactly)
name: soccer-spherical
surface: {kind: tiling, pattern: soccer, curvature: 1, depth: 3}
embed:   {seed: 0}
thicken: {size_mm: 80, thickness_mm: 1.6}
support: {base: pedestal}
