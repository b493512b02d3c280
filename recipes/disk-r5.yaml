# Hyperbolic disk of radius 5: area 2 pi (cosh 5 - 1), 2.8 times radius 4's, at 10 mm a unit (about 95 mm across)
# (the coarser edge, 0.15, keeps the mesh at radius 4's size: 1.6 edges to the 2.4 mm gap; embed.fold keeps the rim's
# tight ruffles from folding through themselves, which at this radius they otherwise do; the embedding takes about
# 18 minutes on 2 cores, past the default limit of 10)
name: disk-r5
surface: {kind: disk, radius: 5, edge_length: 0.15}
embed:   {seed: 0, fold: 0.5, time_limit_s: 3000}
thicken: {scale_mm: 10, thickness_mm: 1.6}
support: {base: pedestal}
