# Hyperbolic disk of radius 3: area 2 pi (cosh 3 - 1); printed at the same scale as the other disks so their sizes compare
name: disk-r3
surface: {kind: disk, radius: 3, edge_length: 0.1}
embed:   {seed: 0}
thicken: {scale_mm: 14, thickness_mm: 1.6}
support: {base: pedestal}
