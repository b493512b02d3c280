# The (2,3,7) triangle tiling, four layers deep, its triangles in two colours
name: tiling-237
surface: {kind: tiling, pattern: "2,3,7", depth: 4}
embed:   {seed: 1}
thicken: {size_mm: 110, thickness_mm: 1.6, emboss_height_mm: 0.6}
support: {base: pedestal}
