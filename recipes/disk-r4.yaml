# Hyperbolic disk of radius 4: area 2 pi (cosh 4 - 1); printed at the same scale as the other disks so their sizes compare
name: disk-r4
surface: {kind: disk, radius: 4, edge_length: 0.12}
embed:   {seed: 0}
thicken: {scale_mm: 14, thickness_mm: 1.6}
# tips 6.5 mm apart (default 6): 475 tips instead of 526 hold its ruffles, and the supports add at most 60 % to the bare print's time
support: {base: pedestal, spacing_mm: 6.5}
