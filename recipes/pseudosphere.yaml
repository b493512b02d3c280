# The pseudosphere past Beltrami's rim: the band 0.6 <= y <= 8 of the half-plane, rolled up; it ruffles where y < 1 and stands on its ruffled rim
# Its trees' branches start as thick as its wall (1.6 mm, not the default 1 mm): sturdier, and the print has no part thinner than the wall but the tips
name: pseudosphere
surface:   {kind: pseudosphere, y_min: 0.6, y_max: 8.0, edge_length: 0.06}
embed:     {bending: 0.01, seed: 0}
thicken:   {size_mm: 90, thickness_mm: 1.6}
simplify:  {max_faces: 200000}
support:   {base: rim, orient: [0, 0, 0], branch_mm: 1.6}
validate:  {printer: {bed_mm: [250, 210, 210], nozzle_mm: 0.4, layer_mm: 0.2, min_wall_mm: 0.8}}
