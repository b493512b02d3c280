# The radius-4 disk with its concentric disks of radius 1, 2, 3 and 4 as coloured rings (a multi-colour 3MF)
name: disks-concentric
surface: {kind: disk, radius: 4, rings: [1, 2, 3, 4], edge_length: 0.12}
embed:   {seed: 0}
thicken: {scale_mm: 14, thickness_mm: 1.6}
support: {base: pedestal}
