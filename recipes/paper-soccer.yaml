# Paper template: the hyperbolic soccer ball, one piece per hexagon and heptagon, three layers of tiles
name: paper-soccer
make: [paper]
surface: {kind: tiling, pattern: soccer, depth: 3}
paper:   {scale_mm: 60, page: A4}
