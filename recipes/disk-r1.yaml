# Hyperbolic disk of radius 1: area 2 pi (cosh 1 - 1); printed at the same scale as the other disks so their sizes compare
name: disk-r1
surface: {kind: disk, radius: 1, edge_length: 0.08}
embed:   {seed: 0}
thicken: {scale_mm: 14, thickness_mm: 1.6}
support: {base: pedestal}
