# Hyperbolic disk of radius 4: area 2 pi (cosh 4 - 1); printed at the same scale as the other disks so their sizes compare
name: disk-r4
surface: {kind: disk, radius: 4, edge_length: 0.12}
embed:   {seed: 0}
thicken: {scale_mm: 14, thickness_mm: 1.6}
support: {base: pedestal}
