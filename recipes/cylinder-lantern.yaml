# The paper lantern: the points within 1 of a closed geodesic of length 5 (the half-plane modulo z -> e^5 z)
name: cylinder-lantern
surface: {kind: cylinder, core_length: 5, width: 1.0, edge_length: 0.1}
embed:   {seed: 0}
thicken: {size_mm: 100, thickness_mm: 1.6}
support: {base: rim}
